#pragma once
// The paper's appendix feature sets (td, lsf9, tdpsd_paper, ninapro, sampen, enhanced_td), built
// from standard definitions of their features, and the wavelet transform that NinaPro's mDWT needs.
// docs/features.md lists every set, its layout and defaults, and where the authors' code differs.
//
//   myoflow-features in=filtered out=features sets=td,ninapro options=td.threshold=1
//
//   std::vector<double> scratch(features::wavelet::mdwt_scratch_size(n)), m(features::wavelet::mdwt_count(n));
//   features::wavelet::mdwt(x, n, m.data(), scratch.data());   // 7 marginals for n = 150
//
// The functions never allocate and never throw; working memory is the caller's. Reentrant.

#include <cstddef>
#include <cstdint>

namespace myoflow::features {
class Registry;
/// Registers td, lsf9, tdpsd_paper, ninapro, sampen and enhanced_td.
void register_appendix_sets(Registry& registry);
}  // namespace myoflow::features

namespace myoflow::features::wavelet {

/// A two-channel analysis filter bank: dec_lo and dec_hi of `length` taps each, applied as
/// convolutions (PyWavelets' dec_lo / dec_hi).
struct Filters {
  const double* dec_lo;
  const double* dec_hi;
  std::uint32_t length;
};

/// Daubechies' db7 (14 taps, 7 vanishing moments). The scaling filter h is Daubechies (1992),
/// "Ten Lectures on Wavelets", Table 6.1, N = 7, normalised to sum h = sqrt(2), rounded to
/// double (the values of PyWavelets' db7); dec_lo[i] = h[13 - i] and dec_hi[i] = (-1)^(i+1) h[i],
/// PyWavelets' convention.
const Filters& db7() noexcept;

/// Length of one level's coefficients in symmetric mode: floor((n + length - 1) / 2).
std::uint32_t dwt_length(std::uint32_t n, std::uint32_t filter_length) noexcept;

/// One level of pywt.dwt(x, mode='symmetric'): the signal is extended by half-sample symmetry
/// (... x1 x0 | x0 x1 ... x[n-1] | x[n-1] x[n-2] ..., repeated if the filter is longer than x),
/// convolved with dec_lo and dec_hi, and every second value kept, starting at index 1:
/// ca[o] = sum_j dec_lo[j] x_ext[2o + 1 - j]. Writes dwt_length() values to ca and to cd.
void dwt_symmetric(const double* x, std::uint32_t n, const Filters& w, double* ca, double* cd) noexcept;

/// Total length of wavedec's output for `level` levels.
std::uint32_t wavedec_length(std::uint32_t n, std::uint32_t filter_length, std::uint32_t level) noexcept;
/// Working memory of wavedec_symmetric, in doubles.
std::size_t wavedec_scratch_size(std::uint32_t n, std::uint32_t filter_length) noexcept;
/// pywt.wavedec(x, level=level, mode='symmetric') concatenated: coeffs = [cA_level, cD_level, ...,
/// cD_1], wavedec_length() values (for db7, level 3, n = 150: 30 + 30 + 47 + 81 = 188).
void wavedec_symmetric(const double* x, std::uint32_t n, const Filters& w, std::uint32_t level, double* coeffs,
                       double* scratch) noexcept;

/// Number of mDWT marginals for the default decomposition (db7, level 3) of n samples:
/// floor(log2(wavedec_length(n, 14, 3))); 7 for n = 150.
std::uint32_t mdwt_count(std::uint32_t n) noexcept;
/// The marginals of a concatenated decomposition C of `total` values, as the paper's appendix
/// (section 4.2 of the reference notes) computes them: for s = 0 .. floor(log2 total) - 1,
/// M_s = sum_{i < K_s} |C_i| with K_s = round(total / 2^(s+1) - 1), rounding half to even as
/// Python's round() does (K = 93, 46, 22, 11, 5, 2, 0 for total = 188).
void mdwt_marginals(const double* coeffs, std::uint32_t total, double* out) noexcept;
/// Working memory of mdwt, in doubles.
std::size_t mdwt_scratch_size(std::uint32_t n) noexcept;
/// NinaPro's mDWT of one channel: wavedec_symmetric with db7 and 3 levels, then mdwt_marginals.
/// Writes mdwt_count(n) values.
void mdwt(const double* x, std::uint32_t n, double* out, double* scratch) noexcept;

}  // namespace myoflow::features::wavelet
