#include "myoflow/filter/reference_filter.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "signal.hpp"

using namespace myoflow;
using namespace myoflow::filter;

namespace {

// windows_raw.npy / windows_filtered.npy: (window, channel, sample).
struct Windows {
  std::size_t n_windows = 0;
  std::uint32_t n_channels = 0, n_samples = 0;
  runtime::NpyArray raw, filtered;
  std::size_t window_size() const { return std::size_t{n_channels} * n_samples; }
  const double* raw_window(std::size_t w) const { return raw.values.data() + w * window_size(); }
  const double* filtered_window(std::size_t w) const { return filtered.values.data() + w * window_size(); }
};

Windows load_windows() {
  Windows w;
  w.raw = test::fixture("filter/windows_raw.npy");
  w.filtered = test::fixture("filter/windows_filtered.npy");
  REQUIRE(w.raw.shape.size() == 3);
  REQUIRE(w.filtered.shape == w.raw.shape);
  w.n_windows = w.raw.shape[0];
  w.n_channels = static_cast<std::uint32_t>(w.raw.shape[1]);
  w.n_samples = static_cast<std::uint32_t>(w.raw.shape[2]);
  return w;
}

// The manifest's measure over one window: max over channels of
// max|got - want| / (1 + max|want| of that window and channel).
double worst_relative_error(const double* got, const double* want, std::uint32_t n_channels, std::uint32_t n_samples) {
  double worst = 0.0;
  for (std::uint32_t c = 0; c < n_channels; ++c) {
    double peak = 0.0, err = 0.0;
    for (std::uint32_t n = 0; n < n_samples; ++n) {
      const std::size_t i = std::size_t{c} * n_samples + n;
      peak = std::max(peak, std::fabs(want[i]));
      err = std::max(err, std::fabs(got[i] - want[i]));
    }
    worst = std::max(worst, err / (1.0 + peak));
  }
  return worst;
}

constexpr double manifest_rtol = 1e-9;  // windows_filtered.npy: |d| <= 1e-9 * (1 + max|y| of that window/channel)

}  // namespace

TEST_SUITE("filter.reference_filter") {

TEST_CASE("each of the 64 windows of windows_raw.npy, filtered alone from zero state, equals windows_filtered.npy to 1e-9 of the window max") {
  const Windows w = load_windows();
  const ReferenceFilter f(butterworth_bandpass_ba({}, 1000.0), w.n_channels, w.n_samples);
  std::vector<double> out(w.window_size());
  double worst = 0.0;
  for (std::size_t i = 0; i < w.n_windows; ++i) {
    f.apply(w.raw_window(i), out.data());
    worst = std::max(worst, worst_relative_error(out.data(), w.filtered_window(i), w.n_channels, w.n_samples));
  }
  CHECK(worst <= manifest_rtol);
}

TEST_CASE("run with b.npy and a.npy themselves, the recurrence is lfilter's: every window within 1e-13 of the window max") {
  const Windows w = load_windows();
  const ReferenceFilter f(TransferFunction{test::fixture("filter/b.npy").values, test::fixture("filter/a.npy").values},
                          w.n_channels, w.n_samples);
  std::vector<double> out(w.window_size());
  double worst = 0.0;
  for (std::size_t i = 0; i < w.n_windows; ++i) {
    f.apply(w.raw_window(i), out.data());
    worst = std::max(worst, worst_relative_error(out.data(), w.filtered_window(i), w.n_channels, w.n_samples));
  }
  CHECK(worst <= 1e-13);
}

TEST_CASE("float windows (raw counts as parsed) give exactly the double-input result") {
  const Windows w = load_windows();
  const ReferenceFilter f(butterworth_bandpass_ba({}, 1000.0), w.n_channels, w.n_samples);
  std::vector<float> in(w.window_size());
  std::vector<double> from_float(w.window_size()), from_double(w.window_size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < w.n_windows; ++i) {
    std::transform(w.raw_window(i), w.raw_window(i) + w.window_size(), in.begin(), [](double v) { return static_cast<float>(v); });
    f.apply(in.data(), from_float.data());
    f.apply(w.raw_window(i), from_double.data());
    differing += test::mismatches(from_float, from_double);
  }
  CHECK(differing == 0);
}

TEST_CASE("windows are independent: window 5 after windows 0-4 gives what it gives first") {
  const Windows w = load_windows();
  const ReferenceFilter f(butterworth_bandpass_ba({}, 1000.0), w.n_channels, w.n_samples);
  std::vector<double> first(w.window_size()), later(w.window_size());
  f.apply(w.raw_window(5), first.data());
  for (std::size_t i = 0; i < 5; ++i) f.apply(w.raw_window(i), later.data());
  f.apply(w.raw_window(5), later.data());
  CHECK(test::mismatches(later, first) == 0);
}

TEST_CASE("the (b, a) and SOS forms agree from zero state to 1e-10 of the window max on all 64 windows") {
  const Windows w = load_windows();
  const ReferenceFilter ref(butterworth_bandpass_ba({}, 1000.0), w.n_channels, w.n_samples);
  StreamingFilter sos(butterworth_bandpass_sos({}, 1000.0), w.n_channels);
  std::vector<double> y_ba(w.window_size()), y_sos(w.window_size());
  double worst = 0.0;
  for (std::size_t i = 0; i < w.n_windows; ++i) {
    ref.apply(w.raw_window(i), y_ba.data());
    sos.reset();
    sos.process(w.raw_window(i), w.n_samples, y_sos.data(), w.n_samples, w.n_channels, w.n_samples);
    worst = std::max(worst, worst_relative_error(y_sos.data(), y_ba.data(), w.n_channels, w.n_samples));
  }
  CHECK(worst <= 1e-10);
}

TEST_CASE("in place (out == in) gives the out-of-place result") {
  const Windows w = load_windows();
  const ReferenceFilter f(butterworth_bandpass_ba({}, 1000.0), w.n_channels, w.n_samples);
  std::vector<double> out(w.window_size()), in_place(w.raw_window(0), w.raw_window(0) + w.window_size());
  f.apply(w.raw_window(0), out.data());
  f.apply(in_place.data(), in_place.data());
  CHECK(test::mismatches(in_place, out) == 0);
}

TEST_CASE("coefficients are divided by a0 and the shorter polynomial padded with zeros, as lfilter does") {
  const ReferenceFilter f(TransferFunction{{2.0, 4.0}, {2.0, 1.0, 0.5}}, 1, 8);
  CHECK(f.order() == 2);
  CHECK(f.ba().b == std::vector<double>{1.0, 2.0, 0.0});
  CHECK(f.ba().a == std::vector<double>{1.0, 0.5, 0.25});
  // y[n] = x[n] + 2 x[n-1] - 0.5 y[n-1] - 0.25 y[n-2] on an impulse: 1, 1.5, -1, 0.125, ...
  const std::vector<double> x{1, 0, 0, 0, 0, 0, 0, 0};
  std::vector<double> y(8);
  f.apply(x.data(), y.data());
  CHECK(y[0] == 1.0);
  CHECK(y[1] == 1.5);
  CHECK(y[2] == -1.0);
  CHECK(y[3] == 0.125);
}

TEST_CASE("unusable coefficients or an empty window throw Exit::usage naming the values") {
  const TransferFunction ba = butterworth_bandpass_ba({}, 1000.0);
  SUBCASE("empty b") {
    const std::string m = test::usage_error([] { ReferenceFilter(TransferFunction{{}, {1.0}}, 1, 150); });
    CHECK_MESSAGE(test::contains(m, "b has 0 and a has 1 coefficients"), m);
  }
  SUBCASE("a[0] = 0") {
    const std::string m = test::usage_error([] { ReferenceFilter(TransferFunction{{1.0}, {0.0, 1.0}}, 1, 150); });
    CHECK_MESSAGE(test::contains(m, "a[0] is 0"), m);
  }
  SUBCASE("a coefficient that is not finite") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const std::string m = test::usage_error([&] { ReferenceFilter(TransferFunction{{1.0, nan}, {1.0}}, 1, 150); });
    CHECK_MESSAGE(test::contains(m, "b[1] is nan"), m);
  }
  SUBCASE("order above the maximum") {
    const std::vector<double> long_a(ReferenceFilter::max_order + 2, 0.1);
    const std::string m = test::usage_error([&] { ReferenceFilter(TransferFunction{{1.0}, long_a}, 1, 150); });
    CHECK_MESSAGE(test::contains(m, "order 65 exceeds the largest supported order 64"), m);
  }
  SUBCASE("0 channels or 0 samples") {
    const std::string m = test::usage_error([&] { ReferenceFilter(ba, 0, 150); });
    CHECK_MESSAGE(test::contains(m, "a window of 0 channels x 150 samples is empty"), m);
    CHECK(test::contains(test::usage_error([&] { ReferenceFilter(ba, 10, 0); }), "10 channels x 0 samples"));
  }
}

}  // TEST_SUITE
