#include "myoflow/features/spectrogram.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <thread>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::features;

namespace {

// spectrogram/manifest.json, spectrograms.npy: "double port: rtol 1e-9, atol 1e-12".
constexpr double rtol = 1e-9;
constexpr double atol = 1e-12;

struct Comparison {
  double max_rel_err = 0.0;  // max |got - expected| / |expected| over nonzero expectations
  std::size_t n_outside = 0;  // values with |got - expected| > atol + rtol |expected|, or not finite
  std::size_t first_outside = 0;
};

void compare(Comparison& r, const double* got, const double* expected, std::size_t n, std::size_t offset = 0) {
  for (std::size_t i = 0; i < n; ++i) {
    const double err = std::abs(got[i] - expected[i]);
    if (expected[i] != 0.0) r.max_rel_err = std::max(r.max_rel_err, err / std::abs(expected[i]));
    if (!std::isfinite(got[i]) || !(err <= atol + rtol * std::abs(expected[i]))) {
      if (r.n_outside++ == 0) r.first_outside = offset + i;
    }
  }
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// The fixture's windows: [window][channel][sample], 10 x 150 at 1000 Hz each.
struct Windows {
  runtime::NpyArray a = test::fixture("filter/windows_filtered.npy");
  std::uint32_t n_windows() const { return static_cast<std::uint32_t>(a.shape[0]); }
  std::uint32_t n_channels() const { return static_cast<std::uint32_t>(a.shape[1]); }
  std::uint32_t n_samples() const { return static_cast<std::uint32_t>(a.shape[2]); }
  FeatureConfig config() const { return {n_channels(), n_samples(), 1000.0}; }
  WindowView view(std::uint32_t w) const {
    return {a.values.data() + std::size_t{w} * n_channels() * n_samples(), n_channels(), n_samples(), 1000.0};
  }
};

}  // namespace

TEST_SUITE("features.spectrogram") {

TEST_CASE("64 filtered windows match scipy's spectrogram to rtol 1e-9 and atol 1e-12") {
  const Windows in;
  const auto expected = test::fixture("spectrogram/spectrograms.npy");  // [window][frame][channel][bin]
  Spectrogram s(in.config());
  REQUIRE(expected.shape.size() == 4);
  REQUIRE(expected.shape[0] == in.n_windows());
  CHECK(s.shape() == Shape{3, {static_cast<std::uint32_t>(expected.shape[1]),
                               static_cast<std::uint32_t>(expected.shape[2]),
                               static_cast<std::uint32_t>(expected.shape[3])}});
  const std::size_t n = s.shape().size();
  std::vector<double> out(n);
  Comparison r;
  std::uint32_t undefined = 0;
  for (std::uint32_t w = 0; w < in.n_windows(); ++w) {
    undefined += s.compute(in.view(w), out.data());
    compare(r, out.data(), expected.values.data() + w * n, n, w * n);
  }
  MESSAGE("spectrogram vs spectrograms.npy: max relative error ", r.max_rel_err);
  INFO("first value outside tolerance: flat index ", r.first_outside);
  CHECK(r.n_outside == 0);
  CHECK(undefined == 0);
}

TEST_CASE("the Hann window and the bin frequencies and frame centres are the fixture's") {
  const Spectrogram s({10, 150, 1000.0});
  const auto hann = test::fixture("spectrogram/hann48_periodic.npy");
  const auto freqs = test::fixture("spectrogram/freqs_hz.npy");
  const auto times = test::fixture("spectrogram/frame_times_s.npy");
  REQUIRE(s.window().size() == hann.size());
  for (std::size_t n = 0; n < hann.size(); ++n) CHECK(s.window()[n] == doctest::Approx(hann.values[n]).epsilon(1e-15));
  REQUIRE(s.n_bins() == freqs.size());
  for (std::uint32_t b = 0; b < s.n_bins(); ++b) CHECK(s.bin_hz(b) == doctest::Approx(freqs.values[b]).epsilon(1e-15));
  REQUIRE(s.n_frames() == times.size());
  for (std::uint32_t f = 0; f < s.n_frames(); ++f)
    CHECK(s.frame_centre_s(f) == doctest::Approx(times.values[f]).epsilon(1e-15));
}

TEST_CASE("a sine on DFT bin k gives A L/4 at k and A L/8 beside it over sqrt(fs 3L/8)") {
  // Periodic Hann: a whole number of cycles per frame has zero mean, and the windowed DFT has
  // only bins k and k +- 1, of A L/4 and A L/8; sum w^2 = 3L/8.
  struct Case {
    std::uint32_t frame, hop, k;
  };
  const double fs_hz = 1000.0, amplitude = 50.0;
  for (const Case c : {Case{48, 34, 6}, Case{32, 16, 4}, Case{25, 10, 3}}) {
    CAPTURE(c.frame);
    const FeatureConfig cfg{2, 150, fs_hz};
    Spectrogram s(cfg, {c.frame, c.hop});
    const double f_hz = c.k * fs_hz / c.frame;
    std::vector<double> x(2 * 150);  // [channel][sample]; channel 1 has another phase
    for (std::uint32_t n = 0; n < 150; ++n) {
      x[n] = amplitude * std::sin(2 * std::numbers::pi * f_hz * n / fs_hz);
      x[150 + n] = amplitude * std::cos(2 * std::numbers::pi * f_hz * n / fs_hz + 0.3);
    }
    std::vector<double> out(s.shape().size());
    CHECK(s.compute({x.data(), 2, 150, fs_hz}, out.data()) == 0);
    CHECK(s.n_frames() == (150 - c.frame) / c.hop + 1);
    CHECK(s.n_bins() == c.frame / 2);
    const double L = c.frame;
    const double scale = 1.0 / std::sqrt(fs_hz * 3.0 * L / 8.0);
    const double peak = amplitude * L / 4.0 * scale;
    for (std::uint32_t f = 0; f < s.n_frames(); ++f)
      for (std::uint32_t ch = 0; ch < 2; ++ch)
        for (std::uint32_t b = 0; b < s.n_bins(); ++b) {
          const std::uint32_t k = b + 1;
          const double want = k == c.k ? peak : (k + 1 == c.k || k == c.k + 1) ? peak / 2.0 : 0.0;
          CHECK(std::abs(out[(f * 2 + ch) * s.n_bins() + b] - want) <= 1e-9 * peak);
        }
  }
}

TEST_CASE("an offset of 1000 counts changes nothing: the frame mean is removed") {
  const Windows in;
  Spectrogram s(in.config());
  const WindowView v = in.view(5);
  std::vector<double> shifted(v.data, v.data + std::size_t{v.n_channels} * v.n_samples);
  for (double& x : shifted) x += 1000.0;
  std::vector<double> a(s.shape().size()), b(s.shape().size());
  s.compute(v, a.data());
  s.compute({shifted.data(), v.n_channels, v.n_samples, 1000.0}, b.data());
  const double peak = *std::max_element(a.begin(), a.end());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) max_diff = std::max(max_diff, std::abs(a[i] - b[i]));
  CHECK(max_diff <= 1e-9 * peak);
}

TEST_CASE("an all-zero channel gives zeros that are not counted as undefined") {
  const Windows in;
  Spectrogram s(in.config());
  const WindowView v = in.view(0);
  std::vector<double> x(v.data, v.data + std::size_t{v.n_channels} * v.n_samples);
  std::fill_n(x.begin() + 3 * v.n_samples, v.n_samples, 0.0);
  std::vector<double> out(s.shape().size());
  CHECK(s.compute({x.data(), v.n_channels, v.n_samples, 1000.0}, out.data()) == 0);
  CHECK(all_finite(out));
  for (std::uint32_t f = 0; f < s.n_frames(); ++f)
    for (std::uint32_t b = 0; b < s.n_bins(); ++b) CHECK(out[(f * v.n_channels + 3) * s.n_bins() + b] == 0.0);
}

TEST_CASE("a NaN at sample 40 of channel 2 spoils frames 0 and 1 of that channel only: 48 stand-ins") {
  const Windows in;
  Spectrogram s(in.config());
  const WindowView v = in.view(0);
  std::vector<double> clean(s.shape().size());
  s.compute(v, clean.data());
  std::vector<double> x(v.data, v.data + std::size_t{v.n_channels} * v.n_samples);
  x[2 * v.n_samples + 40] = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> out(s.shape().size());
  const std::uint32_t undefined = s.compute({x.data(), v.n_channels, v.n_samples, 1000.0}, out.data());
  CHECK(all_finite(out));
  // Sample 40 is in the frames starting at 0 and 34 (hop 34, 48 samples each).
  CHECK(undefined == 2 * s.n_bins());
  for (std::uint32_t f = 0; f < s.n_frames(); ++f)
    for (std::uint32_t c = 0; c < v.n_channels; ++c)
      for (std::uint32_t b = 0; b < s.n_bins(); ++b) {
        const std::size_t i = (std::size_t{f} * v.n_channels + c) * s.n_bins() + b;
        CHECK(out[i] == (c == 2 && f < 2 ? 0.0 : clean[i]));
      }
}

TEST_CASE("1/2/3/8 channels give 4 x C x 24 and the fixture's values of those channels") {
  const Windows in;
  const auto expected = test::fixture("spectrogram/spectrograms.npy");  // [window][frame][channel][bin]
  const std::uint32_t n_frames = static_cast<std::uint32_t>(expected.shape[1]);
  const std::uint32_t n_bins = static_cast<std::uint32_t>(expected.shape[3]);
  for (const std::uint32_t n_channels : {1u, 2u, 3u, 8u}) {
    CAPTURE(n_channels);
    Spectrogram s({n_channels, in.n_samples(), 1000.0});
    CHECK(s.shape() == Shape{3, {n_frames, n_channels, n_bins}});
    std::vector<double> out(s.shape().size());
    Comparison r;
    for (std::uint32_t w = 0; w < in.n_windows(); ++w) {
      // The first C channels of a [channel][sample] window are a C-channel window.
      CHECK(s.compute({in.view(w).data, n_channels, in.n_samples(), 1000.0}, out.data()) == 0);
      for (std::uint32_t f = 0; f < n_frames; ++f)
        compare(r, out.data() + std::size_t{f} * n_channels * n_bins,
                &expected.values[expected.shape[3] * (expected.shape[2] * (expected.shape[1] * w + f))],
                std::size_t{n_channels} * n_bins);
    }
    CHECK(all_finite(out));
    CHECK(r.n_outside == 0);
  }
}

TEST_CASE("the registry makes it with frame_samples (default 48) and hop_samples (default 34)") {
  const FeatureSetInfo* info = builtin_registry().find("spectrogram");
  REQUIRE(info != nullptr);
  REQUIRE(info->params.size() == 2);
  CHECK(info->params[0].key == "frame_samples");
  CHECK(info->params[0].default_value == std::to_string(SpectrogramConfig{}.frame_samples));
  CHECK(info->params[1].key == "hop_samples");
  CHECK(info->params[1].default_value == std::to_string(SpectrogramConfig{}.hop_samples));

  const Windows in;
  auto by_default = builtin_registry().create("spectrogram", in.config());
  CHECK(by_default->shape() == Shape{3, {4, 10, 24}});
  std::vector<double> a(by_default->shape().size()), b(a.size());
  by_default->compute(in.view(7), a.data());
  Spectrogram direct(in.config());
  direct.compute(in.view(7), b.data());
  CHECK(a == b);

  auto other = builtin_registry().create("spectrogram", in.config(), {"frame_samples=32", "hop_samples=16"});
  CHECK(other->shape() == Shape{3, {(150 - 32) / 16 + 1, 10, 16}});
  std::vector<double> out(other->shape().size());
  CHECK(other->compute(in.view(7), out.data()) == 0);
  CHECK(all_finite(out));
}

TEST_CASE("impossible frames and hops are refused at set-up") {
  const FeatureConfig cfg{10, 150, 1000.0};
  CHECK_THROWS_AS(Spectrogram(cfg, {151, 34}), Error);
  CHECK_THROWS_AS(Spectrogram(cfg, {1, 1}), Error);
  CHECK_THROWS_AS(Spectrogram(cfg, {48, 0}), Error);
  CHECK_THROWS_AS(Spectrogram({10, 150, 0.0}), Error);
  CHECK_THROWS_AS(Spectrogram({0, 150, 1000.0}), Error);
  CHECK_THROWS_AS(builtin_registry().create("spectrogram", cfg, {"frame_samples=-4"}), Error);
  CHECK_THROWS_AS(builtin_registry().create("spectrogram", cfg, {"hop_samples=x"}), Error);
  CHECK_THROWS_AS(builtin_registry().create("spectrogram", cfg, {"nperseg=48"}), Error);
  CHECK_NOTHROW(Spectrogram(cfg, {150, 1000}));  // one frame of the whole window
}

TEST_CASE("a window of another shape gives zeros that are all counted") {
  Spectrogram s({10, 150, 1000.0});
  std::vector<double> x(9 * 150, 1.0), out(s.shape().size(), 7.0);
  CHECK(s.compute({x.data(), 9, 150, 1000.0}, out.data()) == s.shape().size());
  CHECK(std::all_of(out.begin(), out.end(), [](double v) { return v == 0.0; }));
}

TEST_CASE("4 threads that each make and use and destroy 25 spectrograms agree with one made alone") {
  const Windows in;
  Spectrogram alone(in.config());
  std::vector<double> want(alone.shape().size());
  alone.compute(in.view(3), want.data());
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::vector<double> out(want.size());
      for (int i = 0; i < 25; ++i) {
        Spectrogram s(in.config());
        s.compute(in.view(3), out.data());
        if (out != want) ++mismatches[t];
      }
    });
  for (auto& th : threads) th.join();
  CHECK(mismatches == std::vector<int>(4, 0));
}

}  // TEST_SUITE
