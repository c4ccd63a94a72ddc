#pragma once
// The SCADANN pseudo-labelling heuristic (`pseudo_labels_heuristic`, SCADANN reference §10):
// turns a classifier's softmax sequence into pseudo-labels, removing the segments of
// instabilities that last too long and of an unfinished tail.
//
// State machine, per sequence of N segments (lengths in segments of one hop, 50 ms by default):
//  - the current class c starts as the argmax of the per-class median of the first min(W, N) rows;
//  - while stable, a segment whose prediction (argmax of its row) is c is kept with that label; one
//    that differs starts an instability at s;
//  - while unstable, B = the last <= W rows since s; once |B| == W, the per-class median of B is
//    renormalised to sum 1 and its top class g resolves the instability if its value is > theta
//    (strict). Segments s..i are then kept, all labelled g, if (i - s) < L (L = max_unstable when
//    g == c, max_unstable_transition otherwise), else removed; g becomes c;
//  - on a kept transition (g != previous c) with look_back on, kept segments in [from, s) are
//    relabelled g, where from is the segment before the first entropy jump > entropy_jump nats in
//    the look_back_segments segments before s, or the first of them without a jump;
//  - an instability still open at the end is kept, labelled with the argmax of the median of the
//    WHOLE sequence, if (N - s) < W * theta; otherwise removed.
// Output: one int32 per segment, the pseudo-label or -1 where the heuristic removes the segment.
//
// Inputs as in multiple_vote.hpp ([segment][class] row-major, widened to double, medians in double).
// Stateless and thread-safe; each call allocates its output and scratch once, nothing per segment.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace myoflow::relabel {

/// Lengths in segments (one hop each). Defaults: the reference's values at a 50 ms hop, 11 classes.
struct StabilityConfig {
  std::size_t window = 30;                   // W: unstable buffer and initial window (1.5 s)
  double threshold = 0.65;                   // theta in (0, 1): renormalised median must exceed it; 0.85 for 7 classes
  std::size_t max_unstable = 40;             // L_same: an instability ending on the same class is kept if (i - s) < this (2 s)
  std::size_t max_unstable_transition = 40;  // L_trans: the same for one ending on a new class (2 s)
  bool look_back = false;                    // on for evaluation sessions only, in the reference
  std::size_t look_back_segments = 10;       // L_back (0.5 s)
  double entropy_jump = 0.25;                // nats; a jump must exceed it (strict)
};

/// Throws Error(Exit::usage) naming the field: window == 0, threshold not in (0, 1), entropy_jump
/// negative or not finite.
void check_config(const StabilityConfig& cfg);

/// The config from lengths in seconds (DESIGN: lengths are parameters in seconds), each rounded to
/// the nearest whole number of hops: 1.5 s, 2 s and 0.5 s at a 0.05 s hop give 30, 40 and 10.
/// max_unstable_s sets both L_same and L_trans. Throws Error(Exit::usage) if hop_s <= 0, a length
/// is negative or not finite, or the window rounds to 0 segments; then check_config.
StabilityConfig stability_config_from_seconds(double window_s, double max_unstable_s, double look_back_s, double hop_s,
                                              double threshold, bool look_back);

/// Per segment of one sequence: the pseudo-label kept, or -1 where the heuristic removes it.
/// n == 0 gives an empty vector. Throws Error (see check_softmax, check_config).
std::vector<std::int32_t> stability_labels(const float* probs, std::size_t n, std::size_t classes,
                                           const StabilityConfig& cfg);
std::vector<std::int32_t> stability_labels(const double* probs, std::size_t n, std::size_t classes,
                                           const StabilityConfig& cfg);

/// The heuristic run on each sequence [offsets[s], offsets[s+1]) separately (state, initial class,
/// tail rule and look-back never cross a boundary); n entries. Training sessions cut at every
/// ground-truth recording (label_run_offsets in quality.hpp), evaluation sessions pass {0, n}.
std::vector<std::int32_t> stability_labels(const float* probs, std::size_t n, std::size_t classes,
                                           std::span<const std::size_t> offsets, const StabilityConfig& cfg);
std::vector<std::int32_t> stability_labels(const double* probs, std::size_t n, std::size_t classes,
                                           std::span<const std::size_t> offsets, const StabilityConfig& cfg);

}  // namespace myoflow::relabel
