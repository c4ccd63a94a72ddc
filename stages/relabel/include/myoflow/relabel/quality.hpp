#pragma once
// Pseudo-labels against ground truth, where it exists (DESIGN: report pseudo-label accuracy and
// retention): how many segments the relabeller kept and how many of those it labelled right, and
// the per-recording cut the training-session protocol uses. Stateless, thread-safe.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace myoflow::relabel {

struct PseudoLabelQuality {
  std::size_t total = 0;    // segments compared
  std::size_t kept = 0;     // with a pseudo-label (>= 0)
  std::size_t correct = 0;  // kept and equal to the true label
  /// kept / total, 0 when total == 0.
  double retention() const noexcept { return total == 0 ? 0.0 : static_cast<double>(kept) / static_cast<double>(total); }
  /// correct / kept: the accuracy of the kept labels, 0 when nothing is kept.
  double accuracy() const noexcept { return kept == 0 ? 0.0 : static_cast<double>(correct) / static_cast<double>(kept); }
};

/// Compares pseudo[0 .. n) (-1 = removed) with truth[0 .. n). No allocation.
PseudoLabelQuality pseudo_label_quality(const std::int32_t* pseudo, const std::int32_t* truth, std::size_t n) noexcept;

/// Sequence boundaries cutting wherever the true label changes (the reference's
/// segment_dataset_by_gesture_to_remove_transitions): {0, ..., n}, usable as `offsets` by
/// stability_labels and multiple_vote_labels. n == 0 gives {0, 0}.
std::vector<std::size_t> label_run_offsets(const std::int32_t* truth, std::size_t n);

}  // namespace myoflow::relabel
