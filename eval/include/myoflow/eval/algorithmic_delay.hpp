#pragma once
// The algorithmic delay of a graph: how late a decision is by construction, whatever the
// machine — reported apart from compute and transport (DESIGN section 9). Read from the graph's
// parameters (or the stages' defaults) along the path that feeds the sink:
//   features  half the window: a window's decision describes its centre, window_ms / 2 old when
//             the window is complete;
//   filter    the band-pass's (and notch's) group delay, from its second-order sections, at the
//             passband's geometric centre sqrt(low_hz * high_hz) — the band-pass's centre
//             frequency, near where surface EMG has its power; the mean over the passband and its
//             range are given beside it (a features stage with filter=reference: the same design,
//             applied per window);
//   relabel   mv: a segment is decided half_window - 1 segments after it (its centred vote window
//             is then complete); heuristic: no fixed delay — a stable run extends at once, a kept
//             instability waits up to max_unstable_s, and the first decision of a sequence waits
//             for window_s of rows.
// Delays are in milliseconds of signal; at pace xN they pass N times faster on the wall clock.

#include <string>
#include <vector>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/graph.hpp"

namespace myoflow::eval {

struct DelayTerm {
  std::string node;      // the node it comes from
  std::string what;      // "half window", "filter group delay", "vote delay"
  double ms = 0;         // the figure that enters the total
  std::string detail;    // how it was computed, ranges
  bool on_path = true;   // false: the node does not feed the sink (not in the total)
};

/// The terms of g for the sink node `sink` (of the checked graph), at sample_rate_hz.
/// Throws Error(usage) naming the node and key of a parameter that is not a number.
std::vector<DelayTerm> algorithmic_delay(const pipeline::Graph& g, const pipeline::CheckResult& checked,
                                         const std::string& sink, double sample_rate_hz);

/// Sum of the terms on the path.
double total_ms(const std::vector<DelayTerm>& terms) noexcept;

}  // namespace myoflow::eval
