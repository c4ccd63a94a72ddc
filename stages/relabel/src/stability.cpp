// The SCADANN stability heuristic (SCADANN reference §10, `pseudo_labels_heuristic`), step for step.

#include "myoflow/relabel/stability.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::relabel {
namespace {

// Buffers one call reuses across all its sequences and segments.
struct Scratch {
  std::vector<double> column;   // [row] one class of up to max(W, N) rows, for nth_element
  std::vector<double> median;   // [class]
  std::vector<double> entropy;  // [segment] the look-back segments before s
};

template <class T> std::size_t row_argmax(const T* row, std::size_t classes) noexcept {
  std::size_t best = 0;
  for (std::size_t k = 1; k < classes; ++k)
    if (static_cast<double>(row[k]) > static_cast<double>(row[best])) best = k;
  return best;
}

// Shannon entropy (nats) of a row renormalised to sum 1; 0 log 0 = 0.
template <class T> double entropy(const T* row, std::size_t classes) noexcept {
  double sum = 0.0;
  for (std::size_t k = 0; k < classes; ++k) sum += static_cast<double>(row[k]);
  double h = 0.0;
  for (std::size_t k = 0; k < classes; ++k) {
    const double q = static_cast<double>(row[k]) / sum;
    if (q > 0.0) h -= q * std::log(q);
  }
  return h;
}

// LOOK_BACK(s, g): kept segments in [from, s) become g. lo = max(0, s - L_back); from = lo + k for
// the first k with H[lo+k+1] - H[lo+k] > jump (the segment before the jump), else lo. The reference
// relabels up to L_back consecutive kept entries from the first kept one at or after `from`; as
// entries from s on are already g, that is exactly every kept segment in [from, s).
template <class T>
void look_back(const T* probs, std::size_t classes, std::size_t s, std::int32_t g, const StabilityConfig& cfg,
               std::vector<double>& h, std::int32_t* out) noexcept {
  const std::size_t lo = s >= cfg.look_back_segments ? s - cfg.look_back_segments : 0;
  for (std::size_t t = lo; t < s; ++t) h[t - lo] = entropy(probs + t * classes, classes);
  std::size_t from = lo;
  for (std::size_t k = 0; lo + k + 1 < s; ++k)
    if (h[k + 1] - h[k] > cfg.entropy_jump) {
      from = lo + k;
      break;
    }
  for (std::size_t t = from; t < s; ++t)
    if (out[t] >= 0) out[t] = g;
}

template <class T>
void heuristic_one(const T* probs, std::size_t n, std::size_t classes, const StabilityConfig& cfg, Scratch& sc,
                   std::int32_t* out) noexcept {
  if (n == 0) return;
  const std::size_t w = cfg.window;
  double* const med = sc.median.data();
  auto median_class = [&](std::size_t first, std::size_t count) {
    column_medians(probs + first * classes, count, classes, sc.column.data(), med);
    return argmax(med, classes);
  };

  std::size_t c = median_class(0, std::min(w, n));  // initial class: the first min(W, N) rows
  bool stable = true;
  std::size_t s = 0;  // start of the current instability
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t pred = row_argmax(probs + i * classes, classes);
    if (stable && pred != c) {
      stable = false;
      s = i;  // B restarts empty
    }
    if (!stable) {
      // B = the last <= W rows since s, i.e. rows [max(s, i + 1 - W), i]; tested once it holds W.
      if (i - s + 1 >= w) {
        column_medians(probs + (i + 1 - w) * classes, w, classes, sc.column.data(), med);
        double sum = 0.0;
        for (std::size_t k = 0; k < classes; ++k) sum += med[k];
        if (sum > 0.0) {  // all-zero medians (possible only with exact zeros) never resolve
          for (std::size_t k = 0; k < classes; ++k) med[k] /= sum;
          const std::size_t g = argmax(med, classes);
          if (med[g] > cfg.threshold) {  // instability resolved
            stable = true;
            const std::size_t old = c;
            c = g;
            const std::size_t limit = g == old ? cfg.max_unstable : cfg.max_unstable_transition;
            if (i - s < limit) {
              const auto label = static_cast<std::int32_t>(g);
              std::fill(out + s, out + i + 1, label);
              if (g != old && cfg.look_back) look_back(probs, classes, s, label, cfg, sc.entropy, out);
            }
            // else segments s..i stay removed; B restarts empty at the next instability
          }
        }
      }
    } else {
      out[i] = static_cast<std::int32_t>(pred);  // stable: the segment keeps its own prediction (== c)
    }
  }
  // Tail: an instability still open is kept if shorter than W * theta, labelled by the median of
  // the WHOLE sequence.
  if (!stable && static_cast<double>(n - s) < static_cast<double>(w) * cfg.threshold) {
    const auto g = static_cast<std::int32_t>(median_class(0, n));
    std::fill(out + s, out + n, g);
  }
}

template <class T>
std::vector<std::int32_t> heuristic_impl(const T* probs, std::size_t n, std::size_t classes,
                                         std::span<const std::size_t> offsets, const StabilityConfig& cfg) {
  check_config(cfg);
  check_softmax(probs, n, classes, "probs");
  check_offsets(offsets, n);
  std::vector<std::int32_t> out(n, -1);
  if (n == 0) return out;
  std::size_t longest = 0;
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) longest = std::max(longest, offsets[s + 1] - offsets[s]);
  Scratch sc;
  sc.column.resize(std::max(longest, cfg.window));
  sc.median.resize(classes);
  sc.entropy.resize(cfg.look_back_segments);
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    const std::size_t a = offsets[s], b = offsets[s + 1];
    heuristic_one(probs + a * classes, b - a, classes, cfg, sc, out.data() + a);
  }
  return out;
}

}  // namespace

void check_config(const StabilityConfig& cfg) {
  if (cfg.window == 0)
    throw Error(Exit::usage, "stability window is 0 segments; it must be at least 1 (30 = 1.5 s at 50 ms)");
  if (!(cfg.threshold > 0.0 && cfg.threshold < 1.0))
    throw Error(Exit::usage, "stability threshold is {}; it must lie in (0, 1) (0.65 for 11 classes, 0.85 for 7)",
                cfg.threshold);
  if (!std::isfinite(cfg.entropy_jump) || cfg.entropy_jump < 0.0)
    throw Error(Exit::usage, "look-back entropy jump is {} nats; it must be finite and >= 0 (0.25)", cfg.entropy_jump);
}

StabilityConfig stability_config_from_seconds(double window_s, double max_unstable_s, double look_back_s, double hop_s,
                                              double threshold, bool look_back_on) {
  if (!std::isfinite(hop_s) || hop_s <= 0.0) throw Error(Exit::usage, "hop is {} s; it must be > 0 (0.05)", hop_s);
  const std::array<std::pair<const char*, double>, 3> lengths{
      {{"stability window", window_s}, {"longest kept instability", max_unstable_s}, {"look-back", look_back_s}}};
  for (const auto& [name, v] : lengths)
    if (!std::isfinite(v) || v < 0.0 || v / hop_s > 1e9)
      throw Error(Exit::usage, "{} is {} s at a {} s hop; it must be finite, >= 0 and under 1e9 hops", name, v, hop_s);
  auto segments = [hop_s](double seconds) { return static_cast<std::size_t>(std::llround(seconds / hop_s)); };
  StabilityConfig cfg;
  cfg.window = segments(window_s);
  if (cfg.window == 0)
    throw Error(Exit::usage, "stability window of {} s is 0 segments at a {} s hop; it must be at least one hop",
                window_s, hop_s);
  cfg.max_unstable = cfg.max_unstable_transition = segments(max_unstable_s);
  cfg.look_back_segments = segments(look_back_s);
  cfg.threshold = threshold;
  cfg.look_back = look_back_on;
  check_config(cfg);
  return cfg;
}

std::vector<std::int32_t> stability_labels(const float* probs, std::size_t n, std::size_t classes,
                                           const StabilityConfig& cfg) {
  const std::array<std::size_t, 2> whole{0, n};
  return heuristic_impl(probs, n, classes, whole, cfg);
}
std::vector<std::int32_t> stability_labels(const double* probs, std::size_t n, std::size_t classes,
                                           const StabilityConfig& cfg) {
  const std::array<std::size_t, 2> whole{0, n};
  return heuristic_impl(probs, n, classes, whole, cfg);
}
std::vector<std::int32_t> stability_labels(const float* probs, std::size_t n, std::size_t classes,
                                           std::span<const std::size_t> offsets, const StabilityConfig& cfg) {
  return heuristic_impl(probs, n, classes, offsets, cfg);
}
std::vector<std::int32_t> stability_labels(const double* probs, std::size_t n, std::size_t classes,
                                           std::span<const std::size_t> offsets, const StabilityConfig& cfg) {
  return heuristic_impl(probs, n, classes, offsets, cfg);
}

}  // namespace myoflow::relabel
