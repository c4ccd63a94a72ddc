#pragma once
// Shared by the filter tests: sine probes, steady-state gain, and the error measure of the
// fixtures' manifest (|got - want| relative to 1 + the largest |want| of the row).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include "myoflow/filter/sos.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::test {

/// sin(2 pi f n / fs), n = 0..n_samples-1.
inline std::vector<double> sine(double freq_hz, double sample_rate_hz, std::size_t n_samples) {
  std::vector<double> x(n_samples);
  for (std::size_t n = 0; n < n_samples; ++n)
    x[n] = std::sin(2.0 * std::numbers::pi * freq_hz * static_cast<double>(n) / sample_rate_hz);
  return x;
}

inline double rms(const double* x, std::size_t n) {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += x[i] * x[i];
  return std::sqrt(s / static_cast<double>(n));
}

/// Steady-state gain in dB at freq_hz: a sine run from rest for duration_s through the cascade,
/// output RMS over input RMS on the last measure_s seconds (a whole number of periods for
/// integer frequencies, so the ratio is exact up to the transient, long gone by then).
inline double sine_gain_db(const filter::Sos& sos, double freq_hz, double sample_rate_hz, double duration_s = 10.0,
                           double measure_s = 2.0) {
  const auto n = static_cast<std::size_t>(duration_s * sample_rate_hz);
  const auto m = static_cast<std::size_t>(measure_s * sample_rate_hz);
  const std::vector<double> x = sine(freq_hz, sample_rate_hz, n);
  std::vector<double> y(n);
  filter::StreamingFilter f(sos, 1);
  f.process(x.data(), n, y.data(), n, 1, static_cast<std::uint32_t>(n));
  return 20.0 * std::log10(rms(y.data() + (n - m), m) / rms(x.data() + (n - m), m));
}

/// The message of the myoflow::Error(Exit::usage) that f throws, or a description of what it did
/// instead (so a failing CHECK shows it).
template <class F> std::string usage_error(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    if (e.code() != Exit::usage) return "Error with exit code " + std::to_string(static_cast<int>(e.code())) + ": " + e.what();
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a myoflow::Error: ") + e.what();
  }
  return "nothing thrown";
}

/// How many elements differ (a length difference counts as that many): 0 means bit for bit.
template <class T> std::size_t mismatches(const std::vector<T>& got, const std::vector<T>& want) {
  std::size_t n = got.size() > want.size() ? got.size() - want.size() : want.size() - got.size();
  for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) n += got[i] != want[i];
  return n;
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace myoflow::test
