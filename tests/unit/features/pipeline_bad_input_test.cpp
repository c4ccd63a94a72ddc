// What the features stage refuses besides bad blocks (those are filter::check_block's): values a
// FeatureFrame's float32 cannot hold, from an input out of range.

#include <cmath>
#include <limits>
#include <vector>

#include <doctest/doctest.h>

#include "myoflow/features/pipeline.hpp"

using namespace myoflow::features;

TEST_SUITE("features.pipeline") {

TEST_CASE("fits_float32: 3e38 fits, 4e38, Inf and NaN do not") {
  std::vector<double> v = {0.0, -1.5, 3e38, -3e38};
  CHECK(fits_float32(v.data(), v.size()));
  for (double bad : {4e38, -4e38, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    v.back() = bad;
    CHECK_FALSE(fits_float32(v.data(), v.size()));
  }
  CHECK(fits_float32(v.data(), 0));
}

TEST_CASE("a window of samples of 1e30 gives a variance of about 1e60, beyond float32, which fits_float32 catches") {
  // The variance squares samples: 1e30 per sample gives about 1e60, finite in double only.
  PipelineConfig cfg;
  cfg.sets = {"var"};
  FeaturePipeline fp(cfg, 2, 1000.0);
  std::vector<float> block(2 * 64);
  for (std::size_t i = 0; i < block.size(); ++i) block[i] = (i % 3 == 0 ? 1e30f : -1e30f);
  bool any = false, all_fit = true;
  for (int b = 0; b < 4; ++b)
    fp.push(block.data(), 64, 64, 0, static_cast<std::uint64_t>(b) * 64, -1, [&](const FeatureOutput& o) {
      any = true;
      all_fit = all_fit && fits_float32(o.values, o.shape.size());
    });
  REQUIRE(any);
  CHECK_FALSE(all_fit);
}

}  // TEST_SUITE
