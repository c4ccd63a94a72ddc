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
//   - every output must be finite.
// A verdict names each failed test with its numbers (kept on disk beside a rejected model).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "myoflow/adapt/dataset.hpp"
#include "myoflow/model/network.hpp"

namespace myoflow::adapt {

struct GuardConfig {
  double max_drop = 0.05;         // source validation accuracy may fall by at most this
  double min_agreement = 0.5;     // with the kept pseudo-labels
  double min_class_ratio = 0.5;   // classes predicted on the target: candidate / current
  std::size_t min_pseudo = 1;     // fewer kept pseudo-labels: the agreement tests are skipped
};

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
};

struct GuardVerdict {
  bool accepted = false;
  std::string reason;  // "accepted: ..." or the failed tests, one sentence each
};

/// Throws Error(usage) for a bound outside its range (max_drop in [0, 1], min_agreement and
/// min_class_ratio in [0, 1]).
void check(const GuardConfig& cfg);

GuardVerdict judge(const GuardConfig& cfg, const GuardMeasures& m);

/// Share of the windows of `d` whose argmax (eval mode) is their label; 0 for an empty set.
double source_accuracy(model::Network& net, const Dataset& d);

/// Evaluates both networks (eval mode) on the source validation windows and the target windows;
/// pseudo holds one class index per target window, -1 where not kept.
/// start_source_accuracy is left unknown (-1): the caller measures the starting model once
/// (source_accuracy) and sets it.
GuardMeasures measure_guard(model::Network& current, model::Network& candidate, const Dataset& source_validation,
                            const Examples& target, std::span<const std::int32_t> pseudo);

}  // namespace myoflow::adapt
