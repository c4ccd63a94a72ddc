#pragma once
// Second-order IIR notch (mains rejection), as scipy.signal.iirnotch(f0_hz, quality,
// fs=sample_rate_hz), operation for operation (bit for bit where NumPy's cos and tan are the C
// library's): zeros on the unit circle at +-f0, poles just inside, so f0 is removed completely
// in steady state and the response is 1 at DC and at Nyquist.
//
//   -3 dB bandwidth = f0_hz / quality   (e.g. 50 Hz, quality 30: a 1.67 Hz wide notch)
//
// The pole radius sets how long the notch takes to settle: about quality * fs / (pi f0) samples
// per e-fold (about 190 samples, 0.19 s, for 50 Hz, quality 30, fs 1000 Hz).
// Pure function; thread-safe. Combine it with the band-pass through concat().

#include "myoflow/filter/sos.hpp"

namespace myoflow::filter {

/// One section [b0 b1 b2 1 a1 a2]. Throws myoflow::Error(Exit::usage), naming the values, unless
/// 0 < f0_hz < sample_rate_hz / 2 and quality > 0, all finite.
Sos notch_sos(double f0_hz, double quality, double sample_rate_hz);

}  // namespace myoflow::filter
