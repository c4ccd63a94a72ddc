#include "myoflow/filter/group_delay.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

namespace myoflow::filter {
namespace {

// Group delay of p0 + p1 z^-1 + p2 z^-2 at z = e^{j w}, in samples; NaN where P vanishes.
double polynomial_delay(double p0, double p1, double p2, double w) noexcept {
  const std::complex<double> e1 = std::polar(1.0, -w), e2 = std::polar(1.0, -2 * w);
  const std::complex<double> value = p0 + p1 * e1 + p2 * e2;
  const std::complex<double> ramp = p1 * e1 + 2.0 * p2 * e2;  // sum of k p_k e^{-j w k}
  const double scale = std::abs(p0) + std::abs(p1) + std::abs(p2);
  if (std::abs(value) <= 1e-12 * scale) return std::numeric_limits<double>::quiet_NaN();
  return (ramp / value).real();
}

}  // namespace

double group_delay_samples(const Sos& sos, double f_hz, double fs_hz) noexcept {
  const double w = 2 * std::numbers::pi * f_hz / fs_hz;
  double tau = 0;
  for (const auto& s : sos.sections)
    tau += polynomial_delay(s[0], s[1], s[2], w) - polynomial_delay(s[3], s[4], s[5], w);
  return tau;
}

GroupDelayRange group_delay_over(const Sos& sos, double low_hz, double high_hz, double fs_hz, int points) noexcept {
  points = std::max(points, 2);
  GroupDelayRange r{0, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int i = 0; i < points; ++i) {
    const double f = low_hz + (high_hz - low_hz) * i / (points - 1);
    const double tau = group_delay_samples(sos, f, fs_hz);
    r.mean += tau / points;
    r.min = std::min(r.min, tau);
    r.max = std::max(r.max, tau);
  }
  return r;
}

}  // namespace myoflow::filter
