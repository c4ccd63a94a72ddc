#pragma once
// MV, the multiple-vote baseline (SCADANN reference §9), and the primitives the stability
// heuristic shares with it: softmax validation, sequence boundaries, per-class medians.
//
// Input layout everywhere: `probs` is [segment][class], row-major, n x classes, one softmax vector
// per 50 ms segment in time order. float32 inputs are widened to double before any arithmetic;
// medians are computed in double with the NumPy convention (even count: mean of the two middle
// values). Every label is a class index in [0, classes).
//
// Stateless and thread-safe: each call allocates its output and one scratch buffer, nothing per
// segment. Bad input throws myoflow::Error (Exit::data for data, Exit::usage for parameters).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace myoflow::relabel {

/// Throws Error(Exit::data) unless classes > 0 and every value of probs[0 .. n*classes) is finite
/// and >= 0 with every row summing to more than 0. `what` names the input in the message
/// (e.g. a file name). n == 0 is valid (probs may then be null).
void check_softmax(const float* probs, std::size_t n, std::size_t classes, const char* what = "probs");
void check_softmax(const double* probs, std::size_t n, std::size_t classes, const char* what = "probs");

/// Throws Error(Exit::data) unless `offsets` are sequence boundaries of n rows: at least 2 entries,
/// offsets.front() == 0, offsets.back() == n, non-decreasing. Sequence s is rows
/// [offsets[s], offsets[s+1]) (the fixtures' *_offsets.npy convention; empty sequences allowed).
void check_offsets(std::span<const std::size_t> offsets, std::size_t n);

/// Per-class median of `count` rows starting at `rows` ([row][class], `classes` wide), written to
/// out[0 .. classes). `scratch` holds at least `count` doubles. count must be > 0. No allocation.
void column_medians(const float* rows, std::size_t count, std::size_t classes, double* scratch, double* out) noexcept;
void column_medians(const double* rows, std::size_t count, std::size_t classes, double* scratch, double* out) noexcept;

/// Index of the largest of v[0 .. count), the first one on ties. count must be > 0.
std::size_t argmax(const double* v, std::size_t count) noexcept;

/// MV label of every segment: argmax over classes of the per-class median of rows
/// [max(0, i - half_window), min(n, i + half_window)) -- half_window before, the segment itself and
/// half_window - 1 after (20 = +-1 s at a 50 ms hop, centred, so not causal). Every segment gets a
/// label. n == 0 gives an empty vector. half_window == 0 throws Error(Exit::usage).
std::vector<std::int32_t> multiple_vote_labels(const float* probs, std::size_t n, std::size_t classes,
                                               std::size_t half_window = 20);
std::vector<std::int32_t> multiple_vote_labels(const double* probs, std::size_t n, std::size_t classes,
                                               std::size_t half_window = 20);

/// MV run on each sequence [offsets[s], offsets[s+1]) separately (windows never cross a boundary);
/// the result has n entries. Training sessions cut at every ground-truth recording
/// (label_run_offsets in quality.hpp), evaluation sessions pass {0, n}.
std::vector<std::int32_t> multiple_vote_labels(const float* probs, std::size_t n, std::size_t classes,
                                               std::span<const std::size_t> offsets, std::size_t half_window = 20);
std::vector<std::int32_t> multiple_vote_labels(const double* probs, std::size_t n, std::size_t classes,
                                               std::span<const std::size_t> offsets, std::size_t half_window = 20);

}  // namespace myoflow::relabel
