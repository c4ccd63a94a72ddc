#pragma once
// The guard an adapted model must pass before the adapt stage publishes it (DESIGN section 6):
//   - accuracy on the labelled source validation split must not drop by more than max_drop
//     (absolute, 0.05 = 5 points) against the model in service, nor against the starting
//     (calibration) model: the floor is max(served, start) - max_drop, so the served bound keeps
//     each step small and the start bound keeps the drops of successive swaps from adding up
//     (without it, n accepted swaps could lose up to n * max_drop);
//   - the pseudo-labels must not collapse: on the target windows the online relabeller kept,
//     the candidate must agree with their pseudo-labels on at least min_agreement of them, and
//     it must still predict at least min_class_ratio of the classes the current model predicts
//     there (an adaptation that collapses onto a few classes fails this);
//   - every output must be finite;
//   - on the session being served (target evidence: the session's windows, or its newest ones
//     if the caller held some out of the adaptation), the candidate must not be worse
//     than the served model by more than a margin on label-free evidence: the share of windows
//     the stability heuristic keeps on its softmax sequence (a model that fits the donning holds
//     its prediction through a held gesture), and the distance of its predicted class shares
//     from the calibration session's class prior (a model that has collapsed or swapped classes
//     drifts from it). docs/selfcal.md "The guard" gives the evidence for both.
// A verdict names each failed test with its numbers (kept on disk beside a rejected model).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/network.hpp"
#include "myoflow/relabel/stability.hpp"

namespace myoflow::adapt {

struct GuardConfig {
  double max_drop = 0.05;         // source validation accuracy may fall by at most this
  double min_agreement = 0.5;     // with the kept pseudo-labels
  double min_class_ratio = 0.5;   // classes predicted on the target: candidate / current
  std::size_t min_pseudo = 1;     // fewer kept pseudo-labels: the agreement tests are skipped
  // Target evidence (used when GuardMeasures::target is set): how much worse than the served
  // model the candidate may be on the session's windows (the held-out ones, if any).
  // Share of windows the heuristic keeps, absolute. 1: reported, never refuses (the default of
  // the stage: on the bundled days it refused candidates that gained 20 points, see docs/selfcal.md).
  double max_stability_drop = 0.05;
  double max_prior_increase = 0.0;  // total-variation distance to the calibration class prior: no farther than the served
};

/// Label-free evidence of one model on windows of the served session.
struct TargetEvidence {
  std::size_t windows = 0;
  double stability = 0;       // share of the windows the stability heuristic keeps
  double prior_distance = 0;  // total variation between predicted class shares and the prior, in [0, 1]
  double entropy = 0;         // mean entropy of the softmax, in units of log(classes), in [0, 1]
  std::size_t classes = 0;    // distinct argmax classes
  bool finite = true;
  std::vector<std::int32_t> argmax;  // per window
};

/// Evaluates `net` (eval mode) on `windows` in time order. prior: the calibration session's
/// class shares (one per class, summing to 1); empty = uniform.
TargetEvidence measure_target(model::Network& net, const Examples& windows, const relabel::StabilityConfig& heuristic,
                              std::span<const double> prior = {});

/// Class shares of labelled windows (the calibration prior), one per class.
std::vector<double> class_prior(const Dataset& d, std::size_t classes);

/// How far from `prior` the true class shares of n consecutive windows lie in a stream like the
/// calibration session (`labels`, in time order): the median total variation over every run of
/// n of its windows. A few seconds hold only a few gestures, so even a classifier that is always
/// right predicts shares this far from the prior; the guard counts distances below it as equal.
/// 0 when n reaches the session's length (or labels is empty).
double prior_distance_floor(std::span<const std::int32_t> labels, std::span<const double> prior, std::size_t n);

/// The guard's class-share test: the candidate's distance to the prior is no more than
/// max_increase above the served model's, distances below `floor` (prior_distance_floor)
/// counting as equal.
bool shares_pass(double candidate_distance, double served_distance, double floor, double max_increase);

/// What the guard looks at; measure_guard() fills it from two networks.
struct GuardMeasures {
  double start_source_accuracy = -1;  // the starting (calibration) model's; < 0: not known, not used
  double current_source_accuracy = 0;
  double candidate_source_accuracy = 0;
  std::size_t source_windows = 0;
  double agreement = 1;           // candidate argmax == pseudo-label, over kept target windows
  double current_agreement = 1;   // the same for the current model (for the record)
  std::size_t pseudo_kept = 0;
  std::size_t current_classes = 0, candidate_classes = 0;  // distinct argmax classes on the target
  bool finite = true;
  bool target = false;                       // the target evidence below was measured
  TargetEvidence served_target, candidate_target;
  double prior_floor = 0;  // prior_distance_floor() for the windows the shares were taken over
};

struct GuardVerdict {
  bool accepted = false;
  std::string reason;  // "accepted: ..." or the failed tests, one sentence each
};

/// Throws Error(usage) for a bound outside its range (max_drop in [0, 1], min_agreement and
/// min_class_ratio in [0, 1]).
void check(const GuardConfig& cfg);

GuardVerdict judge(const GuardConfig& cfg, const GuardMeasures& m);

/// The label-free evidence of two first responses on the session's first windows: the
/// calibration model's and the last session's model, each with the session's batch-norm
/// statistics. The guard's class-share test is the evidence that ranked candidates right
/// (docs/selfcal.md), so the last session's model is chosen only if it passes the guard against
/// the calibration model's first response and its class shares are strictly closer to the
/// prior, both clamped at the calibration's floor for as many windows. `m` is measure_guard of
/// the calibration's (current) against the last session's (candidate), with target evidence.
struct FirstChoice {
  bool previous = false;  // serve the last session's model
  std::string reason;     // one sentence with the numbers
  std::string verdict;    // the guard's verdict on the last session's model against the calibration's
};
FirstChoice choose_first_response(const GuardConfig& guard, const GuardMeasures& m);

/// Share of the windows of `d` whose argmax (eval mode) is their label; 0 for an empty set.
double source_accuracy(model::Network& net, const Dataset& d);

/// Evaluates both networks (eval mode) on the source validation windows and the target windows;
/// pseudo holds one class index per target window, -1 where not kept.
/// start_source_accuracy is left unknown (-1): the caller measures the starting model once
/// (source_accuracy) and sets it.
GuardMeasures measure_guard(model::Network& current, model::Network& candidate, const Dataset& source_validation,
                            const Examples& target, std::span<const std::int32_t> pseudo);

}  // namespace myoflow::adapt
