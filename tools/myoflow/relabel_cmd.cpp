// `myoflow relabel`: pseudo-labels from a saved softmax sequence (the output of `myoflow predict`),
// with the SCADANN stability heuristic or MV, optionally scored against the true labels.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/relabel/quality.hpp"
#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::tool {
namespace {

// A 1-D .npy of whole numbers >= lowest (labels, offsets), checked value by value.
std::vector<std::int64_t> read_integers(const std::string& path, const char* what, double lowest) {
  const auto a = runtime::read_npy(path);
  if (a.shape.size() != 1)
    throw Error(Exit::data, "{}: {} must be 1-D, but the array has {} dimensions", path, what, a.shape.size());
  std::vector<std::int64_t> v;
  v.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double x = a.values[i];
    if (!std::isfinite(x) || x != std::floor(x) || x < lowest || x > 9e15)
      throw Error(Exit::data, "{}: {} entry {} is {}; expected a whole number >= {}", path, what, i, x, lowest);
    v.push_back(static_cast<std::int64_t>(x));
  }
  return v;
}

std::size_t segments_of(double seconds, double hop_s, const char* what) {
  if (!std::isfinite(hop_s) || hop_s <= 0.0) throw Error(Exit::usage, "--hop-s is {}; it must be > 0", hop_s);
  const double n = std::round(seconds / hop_s);
  if (!std::isfinite(n) || n < 1.0 || n > 1e9)
    throw Error(Exit::usage, "{} of {} s is {} hops of {} s; it must be at least one hop", what, seconds, n, hop_s);
  return static_cast<std::size_t>(n);
}

}  // namespace

int run_relabel(const RelabelOptions& o) {
  if (o.method != "heuristic" && o.method != "mv")
    throw Error(Exit::usage, "--method is '{}'; it must be heuristic or mv", o.method);
  if (o.per_recording && o.labels.empty())
    throw Error(Exit::usage, "--per-recording cuts at every change of the true label: it needs --labels");
  if (o.per_recording && !o.offsets.empty())
    throw Error(Exit::usage, "give --offsets or --per-recording, not both");

  const auto p = runtime::read_npy(o.probs);
  if (p.dtype != "<f4" && p.dtype != "<f8")
    throw Error(Exit::data, "{}: probabilities are stored as '{}'; expected float32 (<f4) or float64 (<f8)", o.probs,
                p.dtype);
  if (p.shape.size() != 2)
    throw Error(Exit::data, "{}: expected (windows, classes), but the array has {} dimensions", o.probs, p.shape.size());
  const std::size_t n = p.shape[0], classes = p.shape[1];
  relabel::check_softmax(p.values.data(), n, classes, o.probs.c_str());

  std::vector<std::int32_t> truth;
  if (!o.labels.empty()) {
    for (std::int64_t y : read_integers(o.labels, "a label", 0)) {
      if (y >= static_cast<std::int64_t>(classes))
        throw Error(Exit::data, "{}: label {} is not a class of the {} in {}", o.labels, y, classes, o.probs);
      truth.push_back(static_cast<std::int32_t>(y));
    }
    if (truth.size() != n) throw Error(Exit::data, "{} holds {} labels for {} windows", o.labels, truth.size(), n);
  }

  std::vector<std::size_t> offsets{0, n};
  if (!o.offsets.empty()) {
    offsets.clear();
    for (std::int64_t v : read_integers(o.offsets, "an offset", 0)) offsets.push_back(static_cast<std::size_t>(v));
    relabel::check_offsets(offsets, n);
  } else if (o.per_recording) {
    offsets = relabel::label_run_offsets(truth.data(), n);
  }
  const std::size_t n_sequences = offsets.size() - 1;

  std::vector<std::int32_t> labels;
  std::string how;
  if (o.method == "heuristic") {
    const auto cfg = relabel::stability_config_from_seconds(o.window_s, o.max_unstable_s, o.look_back_s, o.hop_s,
                                                            o.threshold, o.look_back);
    labels = relabel::stability_labels(p.values.data(), n, classes, offsets, cfg);
    how = fmt::format("heuristic (W {}, theta {}, L {}, look-back {})", cfg.window, cfg.threshold, cfg.max_unstable,
                      cfg.look_back ? fmt::format("{}", cfg.look_back_segments) : std::string("off"));
  } else {
    const std::size_t h = segments_of(o.mv_half_window_s, o.hop_s, "--mv-half-window-s");
    labels = relabel::multiple_vote_labels(p.values.data(), n, classes, offsets, h);
    how = fmt::format("MV (half-window {})", h);
  }
  runtime::write_npy(o.out, {n}, labels.data());

  std::size_t kept = 0;
  for (std::int32_t l : labels) kept += l >= 0 ? 1 : 0;
  std::string accuracy;
  if (!truth.empty()) {
    const auto q = relabel::pseudo_label_quality(labels.data(), truth.data(), n);
    std::size_t right = 0;  // the classifier's own argmax, for comparison
    for (std::size_t i = 0; i < n; ++i) {
      const double* row = p.values.data() + i * classes;
      right += static_cast<std::int32_t>(relabel::argmax(row, classes)) == truth[i] ? 1 : 0;
    }
    accuracy = fmt::format("; pseudo-label accuracy {:.2f} % on kept windows (argmax {:.2f} % on all)",
                           100.0 * q.accuracy(),
                           n == 0 ? 0.0 : 100.0 * static_cast<double>(right) / static_cast<double>(n));
  }
  fmt::print("{}: kept {} of {} ({:.2f} %) in {} sequence{}{}; wrote {}\n", how, kept, n,
             n == 0 ? 0.0 : 100.0 * static_cast<double>(kept) / static_cast<double>(n), n_sequences,
             n_sequences == 1 ? "" : "s", accuracy, o.out);
  return 0;
}

}  // namespace myoflow::tool
