#include "myoflow/filter/notch.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "myoflow/filter/butterworth.hpp"
#include "signal.hpp"

using namespace myoflow;
using namespace myoflow::filter;

TEST_SUITE("filter.notch") {

TEST_CASE("a 50 Hz notch of quality 30 at fs 1000 Hz is one section with its zeros on the unit circle at +-50 Hz") {
  const Sos sos = notch_sos(50.0, 30.0, 1000.0);
  REQUIRE(sos.sections.size() == 1);
  const auto& s = sos.sections[0];
  CHECK(s[3] == 1.0);
  CHECK(s[0] == s[2]);  // zeros of modulus 1
  CHECK(s[1] / s[0] == doctest::Approx(-2.0 * std::cos(2.0 * std::numbers::pi * 50.0 / 1000.0)).epsilon(1e-14));
  CHECK(s[5] < 1.0);  // poles inside
}

TEST_CASE("a 50 Hz notch of quality 30 at fs 1000 Hz removes 50 Hz by at least 30 dB") {
  const double gain_db = test::sine_gain_db(notch_sos(50.0, 30.0, 1000.0), 50.0, 1000.0);
  INFO("gain at 50 Hz: " << gain_db << " dB");
  CHECK(gain_db <= -30.0);
}

TEST_CASE("a 50 Hz notch of quality 30 passes 20 Hz and 100 Hz within 0.1 dB") {
  const Sos sos = notch_sos(50.0, 30.0, 1000.0);
  for (double f : {20.0, 100.0}) {
    const double gain_db = test::sine_gain_db(sos, f, 1000.0);
    INFO(f << " Hz: " << gain_db << " dB");
    CHECK(std::fabs(gain_db) <= 0.1);
  }
}

TEST_CASE("a 50 Hz notch of quality 30 is 3 dB down (within 0.2 dB) 50/30/2 Hz either side of 50 Hz") {
  const Sos sos = notch_sos(50.0, 30.0, 1000.0);
  const double half_width_hz = 50.0 / 30.0 / 2.0;
  for (double f : {50.0 - half_width_hz, 50.0 + half_width_hz}) {
    const double gain_db = test::sine_gain_db(sos, f, 1000.0, 20.0, 10.0);
    INFO(f << " Hz: " << gain_db << " dB");
    CHECK(std::fabs(gain_db + 3.0103) <= 0.2);
  }
}

TEST_CASE("band-pass then notch (concat) removes 50 Hz by at least 30 dB and keeps 100 Hz within 0.5 dB") {
  const Sos sos = concat(butterworth_bandpass_sos({}, 1000.0), notch_sos(50.0, 30.0, 1000.0));
  REQUIRE(sos.sections.size() == 5);
  const double at_50 = test::sine_gain_db(sos, 50.0, 1000.0);
  const double at_100 = test::sine_gain_db(sos, 100.0, 1000.0);
  INFO("50 Hz: " << at_50 << " dB, 100 Hz: " << at_100 << " dB");
  CHECK(at_50 <= -30.0);
  CHECK(std::fabs(at_100) <= 0.5);
}

TEST_CASE("impossible notches throw Exit::usage naming the values") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto error = [](double f0, double q, double fs) { return test::usage_error([&] { (void)notch_sos(f0, q, fs); }); };
  SUBCASE("frequency at or above Nyquist") {
    const std::string m = error(500.0, 30.0, 1000.0);
    CHECK_MESSAGE(test::contains(m, "frequency 500 Hz must lie between 0 Hz and the Nyquist frequency 500 Hz"), m);
    CHECK(test::contains(error(60.0, 30.0, 100.0), "frequency 60 Hz"));
  }
  SUBCASE("frequency at or below 0 Hz, or not a number") {
    for (double f0 : {0.0, -50.0, nan}) {
      const std::string m = error(f0, 30.0, 1000.0);
      CHECK_MESSAGE(test::contains(m, "must lie between 0 Hz and the Nyquist frequency"), m);
    }
  }
  SUBCASE("quality not positive") {
    for (double q : {0.0, -1.0, nan}) {
      const std::string m = error(50.0, q, 1000.0);
      CHECK_MESSAGE(test::contains(m, "must be a positive number (bandwidth = 50 Hz / quality)"), m);
    }
  }
  SUBCASE("sample rate not positive") {
    const std::string m = error(50.0, 30.0, 0.0);
    CHECK_MESSAGE(test::contains(m, "sample rate 0 Hz must be a positive number"), m);
  }
}

}  // TEST_SUITE
