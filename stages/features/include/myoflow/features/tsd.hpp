#pragma once
// Khushaba's temporal-spatial descriptors (TSD) as the SCADANN authors' getTSD codes them
// (reference section 4.1). For a matrix V of N samples x K columns, R(V) gives per column
//
//   d1[n] = V[n] - V[n-1], d2[n] = d1[n] - d1[n-1]   (V[-1] = d1[-1] = 0, so both have N values)
//   m0 = sqrt(sum V^2)^0.1 / 0.1,  m2 = (sqrt(sum d1^2) / (N-1))^0.1 / 0.1,
//   m4 = (sqrt(sum d2^2) / (N-1))^0.1 / 0.1
//   m0, m0-m2, m0-m4 (each divided by STDD = std(m0 over the K columns, ddof 1) if K > 2),
//   S = m0 / (|m0-m2| |m0-m4|), IRF = m2 / sqrt(m0 m4), COV = std(V, ddof 1) / mean(V),
//   TEA = sum (d1^2 - V d2)
//
// and then ln|.| of each: 7 K values, feature-major [descriptor][column]. A representation and
// its log-power copy are combined as f = a b / (|a| + |b|), a = R(V), b = R((ln(V^2 + eps))^2),
// eps = 2^-52 (numpy's spacing(1)).
//
// Output (one row-major vector of 7 P + 7 C values for C channels, P = C (C-1) / 2 pairs; 385
// for 10 channels):
//   [descriptor * P + pair]            between channels: f(D), D's columns V[:, i] - V[:, j],
//                                      pairs (i < j) in lexicographic order (0,1), (0,2), ...
//   [7 P + descriptor * C + channel]   within channels: f(V)
// So STDD divides the first three descriptors of both blocks for C >= 3 and of neither for
// C = 2 (one pair, two channels); C = 1 has no between-channel block.
// The reference transposes a block with more columns than samples (KSM1's "if C > N") and then
// fails on the size; here columns stay columns for any C (first reached at C = 18 for N = 150).
//
// Stand-ins: an undefined value (the log of 0, e.g. an all-zero channel; a division by zero;
// a non-finite input) is written as 0 and counted in compute()'s return value. A window of
// another channel count or length gives all zeros, all counted.
// Ownership and threads: scratch is allocated in the constructor; compute() neither allocates
// nor throws. One instance per thread. Input is the band-passed window in raw ADC counts.
//
//   Tsd tsd({10, 150, 1000.0});
//   std::vector<double> out(tsd.shape().size());   // 385
//   const std::uint32_t undefined = tsd.compute(window, out.data());

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include "myoflow/features/feature_set.hpp"

namespace myoflow::features {

class Tsd final : public FeatureSet {
 public:
  /// The seven descriptors, in output order.
  static constexpr std::uint32_t n_descriptors = 7;
  static constexpr std::array<std::string_view, n_descriptors> descriptor_names = {
      "m0", "m0-m2", "m0-m4", "sparseness", "irregularity", "cov", "teager-kaiser"};

  /// Throws Error(usage) for no channel, fewer than 2 samples, or an output too large to index.
  explicit Tsd(const FeatureConfig& cfg);

  /// 7 C (C-1) / 2 + 7 C values for C channels.
  static std::uint64_t size_for(std::uint32_t n_channels) noexcept;

  Shape shape() const noexcept override { return {1, {size_, 1, 1}}; }
  /// Writes shape().size() values to out; returns how many were replaced by the stand-in 0.
  /// `window.sample_rate_hz` is not used (TSD has no time unit).
  std::uint32_t compute(const WindowView& window, double* out) noexcept override;

  std::uint32_t n_pairs() const noexcept { return static_cast<std::uint32_t>(pairs_.size()); }
  /// Index of descriptor d of the pair (i, j), i < j < C, in the output.
  std::uint32_t between_index(std::uint32_t d, std::uint32_t i, std::uint32_t j) const noexcept;
  /// Index of descriptor d of channel c in the output.
  std::uint32_t within_index(std::uint32_t d, std::uint32_t c) const noexcept;

 private:
  struct Moments {  // one column's moments, COV and TEA, before STDD and ln|.|
    double m0, m2, m4, cov, tea;
  };
  static Moments moments(const double* v, std::uint32_t n) noexcept;
  // ln|.| of the 7 descriptors of `n_columns` columns, feature-major, into feat[7 * n_columns].
  static void describe(const Moments* m, std::uint32_t n_columns, double* feat) noexcept;

  std::uint32_t n_channels_;
  std::uint32_t n_samples_;
  std::uint32_t size_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;  // [pair] = (i, j), lexicographic
  std::vector<double> column_;      // [sample], one column of D = V[:, i] - V[:, j]
  std::vector<double> log_power_;   // [sample], (ln(column^2 + eps))^2
  std::vector<Moments> direct_;     // [column], of the block's columns (max(P, C) of them)
  std::vector<Moments> log_;        // [column], the same of their log-power copies
  std::vector<double> a_;           // [descriptor][column], ln|.| of direct_
  std::vector<double> b_;           // [descriptor][column], ln|.| of log_
};

}  // namespace myoflow::features
