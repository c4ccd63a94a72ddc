#pragma once
// Transfer-function form (b, a) of a digital IIR filter, the form the authors' reference code
// designs and runs (scipy.signal.lfilter):
//
//   H(z) = (b[0] + b[1] z^-1 + ... + b[M] z^-M) / (a[0] + a[1] z^-1 + ... + a[N] z^-N),   a[0] = 1
//
// Coefficients are dimensionless, for the sample rate they were designed for. High orders in
// this form are ill-conditioned: the 8th-order 20-495 Hz band-pass must run in double precision
// (in float32 its output is off by ~3e-3 of the signal). Plain values: copy and store freely.

#include <vector>

namespace myoflow::filter {

/// Numerator b and denominator a, coefficient k multiplying z^-k; a[0] = 1.
struct TransferFunction {
  std::vector<double> b, a;
};

}  // namespace myoflow::filter
