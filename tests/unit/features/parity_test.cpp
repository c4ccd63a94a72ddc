// The reference's Appendix A parity window (parity/manifest.json): filtered.npy, the band-passed
// formula window [channel][sample], through the spectrogram and TSD, against spectrogram.npy
// [frame][channel][bin] and tsd.npy [value].

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/features/spectrogram.hpp"
#include "myoflow/features/tsd.hpp"

using namespace myoflow;
using namespace myoflow::features;

namespace {

struct Comparison {
  double max_rel_err = 0.0;   // max |got - expected| / |expected| over nonzero expectations
  std::size_t n_outside = 0;  // values with |got - expected| > atol + rtol |expected|, or not finite
  std::size_t first_outside = 0;
};

Comparison compare(const std::vector<double>& got, const std::vector<double>& expected, double rtol, double atol) {
  Comparison r;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double err = std::abs(got[i] - expected[i]);
    if (expected[i] != 0.0) r.max_rel_err = std::max(r.max_rel_err, err / std::abs(expected[i]));
    if (!std::isfinite(got[i]) || !(err <= atol + rtol * std::abs(expected[i])))
      if (r.n_outside++ == 0) r.first_outside = i;
  }
  return r;
}

struct ParityWindow {
  runtime::NpyArray a = test::fixture("parity/filtered.npy");  // [channel][sample]
  FeatureConfig config() const {
    return {static_cast<std::uint32_t>(a.shape[0]), static_cast<std::uint32_t>(a.shape[1]), 1000.0};
  }
  WindowView view() const { return {a.values.data(), config().n_channels, config().n_samples, 1000.0}; }
};

}  // namespace

TEST_SUITE("features.parity") {

TEST_CASE("the Appendix A window's spectrogram matches parity/spectrogram.npy to rtol 1e-9 and atol 1e-12") {
  const ParityWindow in;
  const auto expected = test::fixture("parity/spectrogram.npy");
  REQUIRE(in.a.shape.size() == 2);
  REQUIRE(expected.shape.size() == 3);
  Spectrogram s(in.config());
  CHECK(s.shape() == Shape{3, {static_cast<std::uint32_t>(expected.shape[0]),
                               static_cast<std::uint32_t>(expected.shape[1]),
                               static_cast<std::uint32_t>(expected.shape[2])}});
  std::vector<double> out(s.shape().size());
  CHECK(s.compute(in.view(), out.data()) == 0);
  REQUIRE(out.size() == expected.size());
  const Comparison r = compare(out, expected.values, 1e-9, 1e-12);  // the manifest's tolerance
  MESSAGE("parity spectrogram: max relative error ", r.max_rel_err);
  INFO("first value outside tolerance: index ", r.first_outside);
  CHECK(r.n_outside == 0);
}

TEST_CASE("the Appendix A window's TSD matches parity/tsd.npy to rtol 1e-9") {
  const ParityWindow in;
  const auto expected = test::fixture("parity/tsd.npy");
  REQUIRE(expected.shape.size() == 1);
  Tsd tsd(in.config());
  CHECK(tsd.shape() == Shape{1, {static_cast<std::uint32_t>(expected.shape[0]), 1, 1}});
  std::vector<double> out(tsd.shape().size());
  CHECK(tsd.compute(in.view(), out.data()) == 0);
  REQUIRE(out.size() == expected.size());
  const Comparison r = compare(out, expected.values, 1e-9, 0.0);  // the manifest's tolerance
  MESSAGE("parity tsd: max relative error ", r.max_rel_err);
  INFO("first value outside tolerance: index ", r.first_outside);
  CHECK(r.n_outside == 0);
}

}  // TEST_SUITE
