#pragma once
// The stability heuristic's lengths from data the adaptation loop may see: the LABELLED
// CALIBRATION (source) session and the calibration model, never a target label.
//
// The paper chose its lengths (1.5 s buffer, 2 s longest kept instability, 0.5 s look-back) for
// its 5 s gesture holds. The rule keeps those proportions to the hold and never goes above them:
//
//   hold  = median length of the source's label runs (consecutive windows of one recording with
//           one label), in windows; the time such a run spans is (hold - 1) * hop_s + window_s;
//   scale = min(1, ((hold - 1) * hop_s + window_s) / paper_hold_s)    (paper_hold_s = 5 s)
//   W     = max(1, round(scale * 1.5 s / hop_s))                      window / buffer
//   L     = max(1, round(scale * 2 s / hop_s))                        both longest kept instabilities
//   lag   = median over runs of the segments at a run's start before the calibration model first
//           predicts the run's label (eval mode) -- how long its predictions trail a change of
//           gesture;
//   look-back on iff lag * hop_s >= min_lag_s (0.1 s: two hops at the paper's 50 ms); its length
//           max(1, round(scale * 0.5 s / hop_s)) widened to cover the lag, never above 0.5 s;
//   theta = the paper's 0.65 (not a length; the paper's value for its evaluation sessions).
//
// 5 s holds (97 windows of 150 ms at a 50 ms hop, 3DC's recordings at 1000 Hz) give the paper's
// 30 / 40 / 10 back; 1.5 s holds (28 such windows, kanoga's motion files) give 9 / 12 / 3.
// Lengths are whole segments; the conversion uses the hop the windows were made with.

#include <cstddef>
#include <cstdint>
#include <span>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/network.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::adapt {

/// What the rule reads from the calibration session.
struct CalibrationHolds {
  double hold = 0;       // median label-run length, segments
  double lag = 0;        // median leading segments of a run not yet predicted as its label
  std::size_t runs = 0;  // label runs counted
};

/// The paper's reference: its lengths and the hold they were chosen for (seconds).
struct HeuristicRule {
  double paper_hold_s = 5.0;
  double window_s = 1.5;
  double max_unstable_s = 2.0;
  double look_back_s = 0.5;
  double min_lag_s = 0.1;  // look-back only when the calibration model trails a change this long
  double threshold = 0.65;
};

/// Label runs of a labelled sequence (a run ends where the label or the recording id changes)
/// and, when `predicted` is not empty (one class per window), the lag of the predictions at
/// each run's start. Throws Error(usage) on size mismatch or no window.
CalibrationHolds calibration_holds(std::span<const std::int32_t> labels, std::span<const std::int32_t> recording,
                                   std::span<const std::int32_t> predicted = {});

/// The heuristic's config from the holds (rule above); hop_s and window_s: the windows' hop and
/// length in seconds. Throws Error(usage) if either is not positive or holds.hold <= 0.
relabel::StabilityConfig heuristic_from_holds(const CalibrationHolds& holds, double hop_s, double window_s,
                                              const HeuristicRule& rule = {});

/// The rule on a labelled calibration session and the model trained on it (eval-mode argmax;
/// the network's weights and statistics are not changed).
relabel::StabilityConfig heuristic_from_calibration(const Dataset& source, model::Network& net, double hop_s,
                                                    double window_s, const HeuristicRule& rule = {},
                                                    CalibrationHolds* holds = nullptr);

}  // namespace myoflow::adapt
