// The stability heuristic's lengths from the labelled calibration session (heuristic_rule.hpp).
#include "myoflow/adapt/heuristic_rule.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "loop.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  const double hi = v[h];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h));
  return 0.5 * (lo + hi);
}

std::size_t segments(double seconds, double hop_s) {
  return static_cast<std::size_t>(std::max(1.0, std::round(seconds / hop_s)));
}
}  // namespace

CalibrationHolds calibration_holds(std::span<const std::int32_t> labels, std::span<const std::int32_t> recording,
                                   std::span<const std::int32_t> predicted) {
  const std::size_t n = labels.size();
  if (n == 0) throw Error(Exit::usage, "calibration holds: the calibration session has no window");
  if (recording.size() != n)
    throw Error(Exit::usage, "calibration holds: {} labels but {} recording ids", n, recording.size());
  if (!predicted.empty() && predicted.size() != n)
    throw Error(Exit::usage, "calibration holds: {} labels but {} predictions", n, predicted.size());
  std::vector<double> lengths, lags;
  for (std::size_t s = 0; s < n;) {
    std::size_t e = s + 1;
    while (e < n && labels[e] == labels[s] && recording[e] == recording[s]) ++e;
    lengths.push_back(static_cast<double>(e - s));
    if (!predicted.empty()) {
      std::size_t lag = 0;
      while (s + lag < e && predicted[s + lag] != labels[s]) ++lag;
      lags.push_back(static_cast<double>(lag));
    }
    s = e;
  }
  CalibrationHolds h;
  h.runs = lengths.size();
  h.hold = median(std::move(lengths));
  h.lag = median(std::move(lags));
  return h;
}

relabel::StabilityConfig heuristic_from_holds(const CalibrationHolds& holds, double hop_s, double window_s,
                                              const HeuristicRule& rule) {
  if (!(hop_s > 0) || !std::isfinite(hop_s)) throw Error(Exit::usage, "heuristic rule: hop {} s must be positive", hop_s);
  if (!(window_s > 0) || !std::isfinite(window_s))
    throw Error(Exit::usage, "heuristic rule: window {} s must be positive", window_s);
  if (!(holds.hold > 0)) throw Error(Exit::usage, "heuristic rule: the calibration holds have no length");
  const double hold_s = (holds.hold - 1) * hop_s + window_s;  // the time a run of `hold` windows spans
  const double scale = std::min(1.0, hold_s / rule.paper_hold_s);
  relabel::StabilityConfig c;
  c.threshold = rule.threshold;
  c.window = segments(scale * rule.window_s, hop_s);
  c.max_unstable = c.max_unstable_transition = segments(scale * rule.max_unstable_s, hop_s);
  c.look_back = holds.lag * hop_s >= rule.min_lag_s;
  const std::size_t cap = segments(rule.look_back_s, hop_s);
  c.look_back_segments =
      std::min(cap, std::max(segments(scale * rule.look_back_s, hop_s), static_cast<std::size_t>(std::ceil(holds.lag))));
  relabel::check_config(c);
  return c;
}

relabel::StabilityConfig heuristic_from_calibration(const Dataset& source, model::Network& net, double hop_s,
                                                    double window_s, const HeuristicRule& rule, CalibrationHolds* holds) {
  check(source, net.n_classes(), "heuristic rule calibration session");
  const std::vector<float> p = detail::probabilities(net, source);
  const std::size_t k = net.n_classes();
  std::vector<std::int32_t> predicted(source.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    const float* row = p.data() + i * k;
    predicted[i] = static_cast<std::int32_t>(std::max_element(row, row + k) - row);
  }
  const CalibrationHolds h = calibration_holds(source.y, source.recording, predicted);
  if (holds != nullptr) *holds = h;
  return heuristic_from_holds(h, hop_s, window_s, rule);
}

}  // namespace myoflow::adapt
