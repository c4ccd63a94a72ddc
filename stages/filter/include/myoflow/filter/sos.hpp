#pragma once
// Second-order sections (SOS): a digital IIR filter as a cascade of biquads, the form the
// streaming filter runs because it stays well conditioned at any order.
//
//   section s:  H_s(z) = (b0 + b1 z^-1 + b2 z^-2) / (a0 + a1 z^-1 + a2 z^-2),   a0 = 1
//   cascade:    H(z)   = H_0(z) H_1(z) ... H_{n-1}(z), applied to the signal in order 0, 1, ...
//
// Coefficients are dimensionless and belong to the sample rate they were designed for. A
// first-order section has b2 = a2 = 0. This is scipy.signal's `sos` array, row for row.
// Plain values: copy, compare and store them freely; nothing here is shared or thread-bound.

#include <array>
#include <vector>

namespace myoflow::filter {

/// A cascade of biquads; each row is [b0 b1 b2 a0 a1 a2] with a0 = 1. No sections is the identity.
struct Sos {
  std::vector<std::array<double, 6>> sections;
};

/// The cascade a then b: the sections of a, followed by those of b. Its response is H_a(z) H_b(z),
/// e.g. concat(butterworth_bandpass_sos(...), notch_sos(50, 30, fs)) for a band-pass with a mains notch.
/// Allocates; does not validate (StreamingFilter does).
Sos concat(const Sos& a, const Sos& b);

}  // namespace myoflow::filter
