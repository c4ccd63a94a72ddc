#include "myoflow/filter/butterworth.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/filter/reference_filter.hpp"
#include "signal.hpp"

using namespace myoflow;
using namespace myoflow::filter;

namespace {

// The manifest gives no tolerance for the coefficients themselves. 1e-13 of the largest one is
// what the reference-mode tolerance (1e-9 of the signal) needs: this 8th-order (b, a) filter
// amplifies coefficient errors by about 1e4. Measured: 3.6e-15 on b, 1.8e-15 on a, 1.1e-15 on sos.
constexpr double coefficient_rtol = 1e-13;

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

double max_abs_diff(const std::vector<double>& got, const std::vector<double>& want) {
  double d = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) d = std::max(d, std::fabs(got[i] - want[i]));
  return d;
}

const BandpassConfig pipeline{20.0, 495.0, 4};  // the design of the fixtures' manifest

}  // namespace

TEST_SUITE("filter.butterworth") {

TEST_CASE("b and a of 20-495 Hz, order 4, fs 1000 Hz equal b.npy and a.npy to 1e-13 of the largest coefficient") {
  const auto b = test::fixture("filter/b.npy");
  const auto a = test::fixture("filter/a.npy");
  const TransferFunction ba = butterworth_bandpass_ba(pipeline, 1000.0);
  REQUIRE(ba.b.size() == b.size());
  REQUIRE(ba.a.size() == a.size());
  CHECK(ba.b.size() == 9);
  CHECK(ba.a[0] == 1.0);
  CHECK(max_abs_diff(ba.b, b.values) <= coefficient_rtol * max_abs(b.values));
  CHECK(max_abs_diff(ba.a, a.values) <= coefficient_rtol * max_abs(a.values));
}

TEST_CASE("the 4 sections pair poles and zeros as scipy's zpk2sos: every row equals sos.npy to 1e-13") {
  const auto sos = test::fixture("filter/sos.npy");
  const Sos got = butterworth_bandpass_sos(pipeline, 1000.0);
  REQUIRE(sos.shape.size() == 2);
  REQUIRE(got.sections.size() == sos.shape[0]);
  std::vector<double> flat;
  for (const auto& s : got.sections) flat.insert(flat.end(), s.begin(), s.end());
  CHECK(max_abs_diff(flat, sos.values) <= coefficient_rtol * max_abs(sos.values));
  for (const auto& s : got.sections) CHECK(s[3] == 1.0);
}

TEST_CASE("attenuates 5 Hz by at least 20 dB at fs 1000 Hz") {
  const double gain_db = test::sine_gain_db(butterworth_bandpass_sos(pipeline, 1000.0), 5.0, 1000.0);
  INFO("gain at 5 Hz: " << gain_db << " dB");
  CHECK(gain_db <= -20.0);
}

TEST_CASE("passes 100 Hz within 0.5 dB at fs 1000 Hz") {
  const double gain_db = test::sine_gain_db(butterworth_bandpass_sos(pipeline, 1000.0), 100.0, 1000.0);
  INFO("gain at 100 Hz: " << gain_db << " dB");
  CHECK(std::fabs(gain_db) <= 0.5);
}

TEST_CASE("is 3 dB down at both edges, 20 Hz and 495 Hz, within 0.1 dB at fs 1000 Hz") {
  const Sos sos = butterworth_bandpass_sos(pipeline, 1000.0);
  for (double f : {20.0, 495.0}) {
    const double gain_db = test::sine_gain_db(sos, f, 1000.0);
    INFO(f << " Hz: " << gain_db << " dB");
    CHECK(std::fabs(gain_db + 3.0103) <= 0.1);
  }
}

TEST_CASE("blocks DC completely: the response to a unit step is below 1e-9 after 2 s at fs 1000 Hz") {
  // The slowest mode is the 495 Hz edge's pole pair, of radius 0.988: 5.6e-6 per second.
  StreamingFilter f(butterworth_bandpass_sos(pipeline, 1000.0), 1);
  std::vector<double> x(2000, 1.0), y(2000);
  f.process(x.data(), x.size(), y.data(), y.size(), 1, 2000);
  CHECK(std::fabs(y.back()) <= 1e-9);
}

TEST_CASE("other designs (order 1 to 6, fs 500 to 4000 Hz) are stable, 3 dB down at their edges within 0.1 dB, and their two forms agree to 1e-6") {
  struct Case {
    BandpassConfig cfg;
    double fs;
  };
  const Case cases[] = {{{10.0, 200.0, 2}, 1000.0}, {{30.0, 350.0, 3}, 1000.0}, {{20.0, 450.0, 1}, 2000.0},
                        {{5.0, 100.0, 6}, 500.0}, {{40.0, 900.0, 5}, 4000.0}};
  for (const Case& c : cases) {
    INFO(c.cfg.low_hz << "-" << c.cfg.high_hz << " Hz, order " << c.cfg.order << ", fs " << c.fs << " Hz");
    const Sos sos = butterworth_bandpass_sos(c.cfg, c.fs);
    const TransferFunction ba = butterworth_bandpass_ba(c.cfg, c.fs);
    REQUIRE(sos.sections.size() == static_cast<std::size_t>(c.cfg.order));
    REQUIRE(ba.b.size() == static_cast<std::size_t>(2 * c.cfg.order + 1));
    REQUIRE(ba.a.size() == ba.b.size());
    CHECK(ba.a[0] == 1.0);
    for (const auto& s : sos.sections) {  // poles inside the unit circle (the stability triangle)
      CHECK(s[3] == 1.0);
      CHECK(std::fabs(s[5]) < 1.0);
      CHECK(std::fabs(s[4]) < 1.0 + s[5]);
    }
    for (double f : {c.cfg.low_hz, c.cfg.high_hz}) {
      const double gain_db = test::sine_gain_db(sos, f, c.fs);
      INFO(f << " Hz: " << gain_db << " dB");
      CHECK(std::fabs(gain_db + 3.0103) <= 0.1);
    }
    // The same filter both ways, from rest, on a mix of in-band and out-of-band tones. The (b, a)
    // form loses digits as the order grows and the poles crowd z = 1 (measured: 2e-8 of the output
    // at order 6, 5-100 Hz, fs 500 Hz; below 1e-13 at orders 1-3), so this checks the design, not
    // the rounding.
    const std::uint32_t n = 2000;
    const double mid_hz = (c.cfg.low_hz + c.cfg.high_hz) / 2.0;
    std::vector<double> x(n);
    for (std::uint32_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / c.fs;
      x[i] = std::sin(2.0 * std::numbers::pi * 3.0 * t) + std::sin(2.0 * std::numbers::pi * mid_hz * t) +
             0.5 * std::sin(2.0 * std::numbers::pi * 0.45 * c.fs * t);
    }
    std::vector<double> y_sos(n), y_ba(n);
    StreamingFilter(sos, 1).process(x.data(), n, y_sos.data(), n, 1, n);
    ReferenceFilter(ba, 1, n).apply(x.data(), y_ba.data());
    CHECK(max_abs_diff(y_sos, y_ba) <= 1e-6 * (1.0 + max_abs(y_sos)));
  }
}

TEST_CASE("impossible band-passes throw Exit::usage naming the values") {
  const auto sos_error = [](BandpassConfig cfg, double fs) {
    return test::usage_error([&] { (void)butterworth_bandpass_sos(cfg, fs); });
  };
  const auto ba_error = [](BandpassConfig cfg, double fs) {
    return test::usage_error([&] { (void)butterworth_bandpass_ba(cfg, fs); });
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();

  SUBCASE("low edge above the high edge") {
    const std::string m = sos_error({300.0, 200.0, 4}, 1000.0);
    CHECK_MESSAGE(test::contains(m, "low edge 300 Hz must be below the high edge 200 Hz"), m);
    CHECK(ba_error({300.0, 200.0, 4}, 1000.0) == m);
  }
  SUBCASE("low edge equal to the high edge") {
    const std::string m = sos_error({100.0, 100.0, 4}, 1000.0);
    CHECK_MESSAGE(test::contains(m, "low edge 100 Hz must be below the high edge 100 Hz"), m);
  }
  SUBCASE("high edge at Nyquist") {
    const std::string m = sos_error({20.0, 500.0, 4}, 1000.0);
    CHECK_MESSAGE(test::contains(m, "high edge 500 Hz must be below the Nyquist frequency 500 Hz (sample rate 1000 Hz)"), m);
  }
  SUBCASE("high edge above Nyquist") {
    const std::string m = ba_error({20.0, 495.0, 4}, 900.0);
    CHECK_MESSAGE(test::contains(m, "high edge 495 Hz must be below the Nyquist frequency 450 Hz"), m);
  }
  SUBCASE("low edge at 0 Hz or below") {
    CHECK_MESSAGE(test::contains(sos_error({0.0, 100.0, 4}, 1000.0), "low edge 0 Hz must be above 0 Hz"), sos_error({0.0, 100.0, 4}, 1000.0));
    CHECK(test::contains(sos_error({-5.0, 100.0, 4}, 1000.0), "low edge -5 Hz must be above 0 Hz"));
  }
  SUBCASE("order below 1 or above the maximum") {
    for (int order : {0, -1, max_butterworth_order + 1}) {
      const std::string m = sos_error({20.0, 495.0, order}, 1000.0);
      CHECK_MESSAGE(test::contains(m, "order " + std::to_string(order) + " must be between 1 and " +
                                             std::to_string(max_butterworth_order)), m);
    }
  }
  SUBCASE("sample rate not positive") {
    for (double fs : {0.0, -1000.0, nan}) {
      const std::string m = sos_error(pipeline, fs);
      CHECK_MESSAGE(test::contains(m, "must be a positive number"), m);
      CHECK_MESSAGE(test::contains(m, "sample rate"), m);
    }
  }
  SUBCASE("an edge that is not a number") {
    const std::string m = sos_error({nan, 495.0, 4}, 1000.0);
    CHECK_MESSAGE(test::contains(m, "must be finite"), m);
  }
}

}  // TEST_SUITE
