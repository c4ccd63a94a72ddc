#include "myoflow/features/tsd.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::features;

namespace {

// features/manifest.json, tsd.npy: "double port: rtol 1e-9".
constexpr double rtol = 1e-9;

struct Comparison {
  double max_rel_err = 0.0;   // max |got - expected| / |expected| over nonzero expectations
  std::size_t n_outside = 0;  // values with |got - expected| > rtol |expected|, or not finite
  std::size_t first_outside = 0;
  void add(double got, double expected, std::size_t index) {
    const double err = std::abs(got - expected);
    if (expected != 0.0) max_rel_err = std::max(max_rel_err, err / std::abs(expected));
    if (!std::isfinite(got) || !(err <= rtol * std::abs(expected)))
      if (n_outside++ == 0) first_outside = index;
  }
};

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
  WindowView view(std::uint32_t w, std::uint32_t n_channels = 0) const {
    return {a.values.data() + std::size_t{w} * this->n_channels() * n_samples(),
            n_channels == 0 ? this->n_channels() : n_channels, n_samples(), 1000.0};
  }
  std::vector<double> copy(std::uint32_t w) const {
    const WindowView v = view(w);
    return {v.data, v.data + std::size_t{v.n_channels} * v.n_samples};
  }
};

}  // namespace

TEST_SUITE("features.tsd") {

TEST_CASE("64 filtered windows match the authors' getTSD to rtol 1e-9") {
  const Windows in;
  const auto expected = test::fixture("features/tsd.npy");  // [window][value]
  Tsd tsd(in.config());
  REQUIRE(expected.shape.size() == 2);
  REQUIRE(expected.shape[0] == in.n_windows());
  CHECK(tsd.shape() == Shape{1, {static_cast<std::uint32_t>(expected.shape[1]), 1, 1}});
  const std::size_t n = tsd.shape().size();
  std::vector<double> out(n);
  Comparison r;
  std::uint32_t undefined = 0;
  for (std::uint32_t w = 0; w < in.n_windows(); ++w) {
    undefined += tsd.compute(in.view(w), out.data());
    for (std::size_t i = 0; i < n; ++i) r.add(out[i], expected.values[w * n + i], w * n + i);
  }
  MESSAGE("tsd vs features/tsd.npy: max relative error ", r.max_rel_err);
  INFO("first value outside tolerance: flat index ", r.first_outside);
  CHECK(r.n_outside == 0);
  CHECK(undefined == 0);
}

TEST_CASE("the layout is 7 descriptors x 45 lexicographic pairs then 7 descriptors x 10 channels") {
  // As the manifest states it: index f*45 + pair, then 315 + f*10 + channel.
  const Tsd tsd({10, 150, 1000.0});
  const std::uint32_t n_pairs = 10 * 9 / 2;
  CHECK(tsd.n_pairs() == n_pairs);
  CHECK(Tsd::size_for(10) == tsd.shape().size());
  for (std::uint32_t d = 0; d < Tsd::n_descriptors; ++d) {
    std::uint32_t pair = 0;
    for (std::uint32_t i = 0; i < 10; ++i)
      for (std::uint32_t j = i + 1; j < 10; ++j) CHECK(tsd.between_index(d, i, j) == d * n_pairs + pair++);
    for (std::uint32_t c = 0; c < 10; ++c)
      CHECK(tsd.within_index(d, c) == Tsd::n_descriptors * n_pairs + d * 10 + c);
  }
}

TEST_CASE("an all-zero channel gives finite values and 7 undefined ones: its own descriptors") {
  const Windows in;
  Tsd tsd(in.config());
  std::vector<double> x = in.copy(0);
  std::fill_n(x.begin() + 4 * in.n_samples(), in.n_samples(), 0.0);
  std::vector<double> out(tsd.shape().size(), 7.0);
  const std::uint32_t undefined = tsd.compute({x.data(), in.n_channels(), in.n_samples(), 1000.0}, out.data());
  CHECK(all_finite(out));
  // ln 0 (m0, m0-m2, m0-m4, TEA) and 0/0 (S, IRF, COV) in the channel's direct copy; the pairs
  // with it are the other channel's signal, defined.
  CHECK(undefined == Tsd::n_descriptors);
  for (std::uint32_t d = 0; d < Tsd::n_descriptors; ++d) CHECK(out[tsd.within_index(d, 4)] == 0.0);
}

TEST_CASE("an all-zero window gives 385 stand-ins of 0") {
  Tsd tsd({10, 150, 1000.0});
  std::vector<double> x(10 * 150, 0.0), out(tsd.shape().size(), 7.0);
  CHECK(tsd.compute({x.data(), 10, 150, 1000.0}, out.data()) == tsd.shape().size());
  CHECK(std::all_of(out.begin(), out.end(), [](double v) { return v == 0.0; }));
}

TEST_CASE("a NaN or an infinity in the window gives finite values and counts the spoiled ones") {
  const Windows in;
  Tsd tsd(in.config());
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    CAPTURE(bad);
    std::vector<double> x = in.copy(1);
    x[2 * in.n_samples() + 77] = bad;
    std::vector<double> out(tsd.shape().size());
    CHECK(tsd.compute({x.data(), in.n_channels(), in.n_samples(), 1000.0}, out.data()) > 0);
    CHECK(all_finite(out));
  }
}

TEST_CASE("1/2/3/8 channels give 7C(C-1)/2 + 7C values whose S and IRF and COV and TEA are the fixture's") {
  // The first C channels of a window are a C-channel window. STDD changes the first three
  // descriptors with C, but S, IRF, COV and TEA of a column do not depend on the other columns.
  const Windows in;
  const auto expected = test::fixture("features/tsd.npy");  // [window][value], 10 channels
  const Tsd ten(in.config());
  const std::size_t n_ten = ten.shape().size();
  for (const std::uint32_t n_channels : {1u, 2u, 3u, 8u}) {
    CAPTURE(n_channels);
    Tsd tsd({n_channels, in.n_samples(), 1000.0});
    CHECK(tsd.shape() == Shape{1, {7 * n_channels * (n_channels - 1) / 2 + 7 * n_channels, 1, 1}});
    CHECK(tsd.n_pairs() == n_channels * (n_channels - 1) / 2);
    std::vector<double> out(tsd.shape().size());
    Comparison r;
    std::uint32_t undefined = 0;
    for (std::uint32_t w = 0; w < in.n_windows(); ++w) {
      undefined += tsd.compute(in.view(w, n_channels), out.data());
      CHECK(all_finite(out));
      const double* want = expected.values.data() + w * n_ten;
      for (std::uint32_t d = 3; d < Tsd::n_descriptors; ++d) {
        for (std::uint32_t i = 0; i < n_channels; ++i) {
          r.add(out[tsd.within_index(d, i)], want[ten.within_index(d, i)], tsd.within_index(d, i));
          for (std::uint32_t j = i + 1; j < n_channels; ++j)
            r.add(out[tsd.between_index(d, i, j)], want[ten.between_index(d, i, j)], tsd.between_index(d, i, j));
        }
      }
    }
    CHECK(undefined == 0);
    INFO("first value outside tolerance: index ", r.first_outside);
    CHECK(r.n_outside == 0);
  }
}

TEST_CASE("20 channels (190 pairs: more columns than the 150 samples) give 1470 finite values") {
  // Windows 0 and 1 lie one after the other, [window][channel][sample]: together 20 channels.
  const Windows in;
  Tsd tsd({20, in.n_samples(), 1000.0});
  CHECK(tsd.shape().size() == 7 * 190 + 7 * 20);
  std::vector<double> out(tsd.shape().size());
  CHECK(tsd.compute(in.view(0, 20), out.data()) == 0);
  CHECK(all_finite(out));
}

TEST_CASE("the registry's tsd for 10 channels x 150 samples at 1000 Hz gives the same 385 values and takes no parameters") {
  const Windows in;
  auto made = builtin_registry().create("tsd", {10, 150, 1000.0});
  Tsd direct(in.config());
  REQUIRE(made->shape() == direct.shape());
  std::vector<double> a(direct.shape().size()), b(a.size());
  for (std::uint32_t w = 0; w < in.n_windows(); w += 9) {
    CHECK(made->compute(in.view(w), a.data()) == 0);
    direct.compute(in.view(w), b.data());
    CHECK(a == b);
  }
  CHECK(builtin_registry().find("tsd")->params.empty());
  CHECK_THROWS_AS(builtin_registry().create("tsd", {10, 150, 1000.0}, {"eps=0"}), Error);
}

TEST_CASE("no channel or a 1-sample window is refused at set-up") {
  CHECK_THROWS_AS(Tsd({0, 150, 1000.0}), Error);
  CHECK_THROWS_AS(Tsd({10, 1, 1000.0}), Error);
}

TEST_CASE("a window of another shape gives 385 stand-ins of 0") {
  Tsd tsd({10, 150, 1000.0});
  std::vector<double> x(10 * 149, 1.0), out(tsd.shape().size(), 7.0);
  CHECK(tsd.compute({x.data(), 10, 149, 1000.0}, out.data()) == tsd.shape().size());
  CHECK(std::all_of(out.begin(), out.end(), [](double v) { return v == 0.0; }));
}

}  // TEST_SUITE
