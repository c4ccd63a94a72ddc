#include "myoflow/filter/group_delay.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "myoflow/filter/butterworth.hpp"

using namespace myoflow;

namespace {
// Phase of the cascade's response at f, for a finite-difference check of the exact formula.
double phase(const filter::Sos& sos, double f, double fs) {
  const double w = 2 * std::numbers::pi * f / fs;
  std::complex<double> h = 1;
  for (const auto& s : sos.sections) {
    const auto z1 = std::polar(1.0, -w), z2 = std::polar(1.0, -2 * w);
    h *= (s[0] + s[1] * z1 + s[2] * z2) / (s[3] + s[4] * z1 + s[5] * z2);
  }
  return std::arg(h);
}
}  // namespace

TEST_SUITE("filter.group_delay") {

TEST_CASE("a pure delay of 2 samples and a symmetric 3-tap FIR delay by 2 and 1 samples at every frequency") {
  const filter::Sos delay{{{0, 0, 1, 1, 0, 0}}};
  const filter::Sos fir{{{1, 2, 1, 1, 0, 0}}};
  for (const double f : {10.0, 100.0, 250.0, 400.0}) {
    CHECK(filter::group_delay_samples(delay, f, 1000) == doctest::Approx(2).epsilon(1e-12));
    CHECK(filter::group_delay_samples(fir, f, 1000) == doctest::Approx(1).epsilon(1e-12));
  }
  CHECK(std::isnan(filter::group_delay_samples(fir, 500, 1000)));  // its zero at Nyquist
}

TEST_CASE("the pipeline's band-pass: exact group delay equals minus the phase slope, 20-495 Hz at fs 1000 Hz") {
  const auto sos = filter::butterworth_bandpass_sos({}, 1000.0);
  for (const double f : {30.0, 99.5, 200.0, 400.0}) {
    const double h = 1e-4;  // Hz
    double dphi = phase(sos, f + h, 1000) - phase(sos, f - h, 1000);
    if (dphi > std::numbers::pi) dphi -= 2 * std::numbers::pi;
    if (dphi < -std::numbers::pi) dphi += 2 * std::numbers::pi;
    const double numeric = -dphi / (2 * std::numbers::pi * 2 * h / 1000);
    CHECK(filter::group_delay_samples(sos, f, 1000) == doctest::Approx(numeric).epsilon(1e-5));
  }
  // A band-pass delays most at its edges; inside, a few samples.
  const auto r = filter::group_delay_over(sos, 20, 495, 1000);
  CHECK(r.min > 0);
  CHECK(r.max > r.mean);
  CHECK(r.min <= filter::group_delay_samples(sos, 99.5, 1000));
}

}  // TEST_SUITE
