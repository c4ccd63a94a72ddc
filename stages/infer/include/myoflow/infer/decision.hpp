#pragma once
// From a classifier's output to the gesture a Prediction reports: LibEMG-style post-processing.
//   reject_below  a top probability under the threshold becomes "no decision" (-1); 0 = off
//   vote          the majority of the last N decisions (ties: the most recent of the tied
//                 classes); it delays a change by about (N - 1) / 2 windows. 1 = off
// A -1 from the classifier (a window it cannot classify) goes into the vote as -1 as well.
// No allocation per decision.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace myoflow::infer {

/// Majority of the last n decisions; before n have been seen, the missing ones count as -1.
class Vote {
 public:
  explicit Vote(std::size_t n);
  std::int32_t add(std::int32_t decision) noexcept;

 private:
  std::vector<std::int32_t> history_;
  std::size_t next_ = 0;
};

class Decider {
 public:
  /// reject_below in [0, 1); vote >= 1. Error(usage) otherwise.
  Decider(double reject_below, std::size_t vote);
  /// The reported gesture for the classifier's decision `g` (-1: none) and its probabilities.
  std::int32_t decide(std::int32_t g, std::span<const float> probabilities) noexcept;
  std::size_t vote_length() const noexcept { return vote_n_; }

 private:
  double reject_below_;
  std::size_t vote_n_;
  Vote vote_;
};

}  // namespace myoflow::infer
