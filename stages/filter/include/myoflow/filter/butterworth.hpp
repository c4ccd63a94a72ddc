#pragma once
// Butterworth band-pass design, computed at run time from the edges, the order and the sample
// rate, step for step as scipy.signal.butter(order, [low_hz, high_hz], btype='bandpass',
// fs=sample_rate_hz) does it:
//   1. analog low-pass prototype: `order` poles on the unit circle, no zeros (buttap);
//   2. edges pre-warped for the bilinear transform: w = 4 tan(pi f / fs) on the fs = 2 scale;
//   3. low-pass -> band-pass around wo = sqrt(w_low w_high), bandwidth w_high - w_low
//      (lp2bp_zpk): 2 * order poles, `order` zeros at s = 0;
//   4. bilinear transform (bilinear_zpk): zeros at z = +1 (order of them) and z = -1 (order);
//   5. zeros, poles and gain to sections (zpk2sos, 'nearest' pairing: the pole pair closest to
//      the unit circle goes last, each with its nearest zeros, the gain in section 0) or to one
//      polynomial pair (zpk2tf).
// The result is a filter of order 2 * order: `order` sections, or 2 * order + 1 coefficients in
// b and in a. Every floating-point step is SciPy's, in SciPy's order, so the coefficients are
// bit for bit those of SciPy 1.10 wherever NumPy computes tan() and complex products with
// plain scalar arithmetic. NumPy's AVX-512 kernels round some of those by one unit in the last
// place, which moves the coefficients by about 1e-15 (relative) and, on near-ties, the order of
// the sections. The reference fixtures are reproduced bit for bit by taking tan(0.495 pi) one
// unit above glibc's correctly rounded value, so they come from such a machine.
//
// Pure functions; thread-safe. They allocate the returned coefficients.

#include "myoflow/filter/sos.hpp"
#include "myoflow/filter/transfer_function.hpp"

namespace myoflow::filter {

/// The band-pass of the pipeline (DESIGN section 1): edges in Hz at the -3 dB points, design order
/// (a band-pass of design order N is a filter of order 2N).
struct BandpassConfig {
  double low_hz = 20.0;
  double high_hz = 495.0;
  int order = 4;
};

/// Largest design order accepted (the (b, a) form is useless long before it).
inline constexpr int max_butterworth_order = 32;

/// `cfg.order` sections, applied in order; the gain sits in section 0.
/// Throws myoflow::Error(Exit::usage), naming the values, unless
/// 0 < low_hz < high_hz < sample_rate_hz / 2, 1 <= order <= max_butterworth_order and every value
/// is finite.
Sos butterworth_bandpass_sos(const BandpassConfig& cfg, double sample_rate_hz);

/// The same filter as one polynomial pair, 2 * cfg.order + 1 coefficients each, a[0] = 1. For the
/// reference mode (ReferenceFilter) only; run it in double precision. Throws as above.
TransferFunction butterworth_bandpass_ba(const BandpassConfig& cfg, double sample_rate_hz);

}  // namespace myoflow::filter
