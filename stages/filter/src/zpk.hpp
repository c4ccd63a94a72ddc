#pragma once
// Internal: zeros, poles and gain, and the scipy.signal steps that design with them (buttap,
// lp2bp_zpk, bilinear_zpk, zpk2tf, zpk2sos). Each step repeats the floating-point operations
// of NumPy/SciPy in their order (complex multiply and Smith's division as NumPy's loops do them,
// numpy.poly's convolution as its complex dot does it, argsort ties in index order), so designs
// agree with SciPy's bit for bit where NumPy's tan, cos and complex products are scalar libm
// arithmetic (checked against SciPy 1.10.1 / NumPy 1.24 on band-passes of order 1 to 9).

#include <complex>
#include <vector>

#include "myoflow/filter/sos.hpp"
#include "myoflow/filter/transfer_function.hpp"

namespace myoflow::filter::detail {

using Complex = std::complex<double>;

struct Zpk {
  std::vector<Complex> z;  // zeros
  std::vector<Complex> p;  // poles
  double k = 1.0;          // gain
};

/// (ar br - ai bi, ar bi + ai br), as NumPy's complex multiply.
Complex mul(Complex a, Complex b) noexcept;
/// Smith's algorithm, as NumPy's complex divide.
Complex div(Complex a, Complex b) noexcept;

/// Analog Butterworth low-pass prototype of the given order, cut-off 1 rad/s (buttap).
Zpk butterworth_prototype(int order);
/// Analog low-pass to band-pass around wo with bandwidth bw, both rad/s (lp2bp_zpk).
Zpk lowpass_to_bandpass(const Zpk& lp, double wo, double bw);
/// Analog to digital by the bilinear transform at sample rate fs (bilinear_zpk).
Zpk bilinear(const Zpk& analog, double fs);

/// Real polynomial with the given roots, highest power first (numpy.poly; the roots must come in
/// conjugate pairs, so the imaginary parts cancel and are dropped).
std::vector<double> poly(const std::vector<Complex>& roots);
/// zpk2tf.
TransferFunction to_tf(const Zpk& zpk);
/// zpk2sos with pairing='nearest' (SciPy's default for digital filters).
Sos to_sos(const Zpk& zpk);

}  // namespace myoflow::filter::detail
