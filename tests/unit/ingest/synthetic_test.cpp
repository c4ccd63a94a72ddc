#include "myoflow/ingest/synthetic.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;

namespace {
double channel_rms(const msg::SampleBlock& b, std::uint32_t c) {
  double s = 0;
  for (std::uint32_t i = 0; i < b.n_samples; ++i) s += static_cast<double>(b.data[c][i]) * static_cast<double>(b.data[c][i]);
  return std::sqrt(s / b.n_samples);
}
}  // namespace

TEST_SUITE("ingest.synthetic") {

TEST_CASE("the same seed gives the same samples") {
  ingest::SyntheticConfig cfg;
  ingest::Synthetic a(cfg), b(cfg);
  msg::SampleBlock x{}, y{};
  for (int i = 0; i < 5; ++i) {
    a.fill(x, 50);
    b.fill(y, 50);
  }
  CHECK(std::memcmp(x.data, y.data, sizeof x.data) == 0);
  CHECK(x.first_sample_index == 200);
}

TEST_CASE("labels follow the gesture schedule and the active channels follow the gesture") {
  ingest::SyntheticConfig cfg;
  cfg.n_channels = 8;
  cfg.n_gestures = 4;
  cfg.gesture_s = 1.0;
  ingest::Synthetic s(cfg);
  msg::SampleBlock b{};
  // 1 s per gesture at 1000 Hz = 20 blocks of 50; average RMS over the second half of gesture 2.
  double rms[8] = {};
  for (int blk = 0; blk < 60; ++blk) {
    const auto label = s.fill(b, 50);
    CHECK(label == blk / 20);
    if (blk >= 50)
      for (std::uint32_t c = 0; c < 8; ++c) rms[c] += channel_rms(b, c);
  }
  // Gesture 2 of 4 centres on channel 4 of 8; the opposite channel 0 is far quieter.
  CHECK(rms[4] > 3 * rms[0]);
}

TEST_CASE("an impossible configuration is refused") {
  ingest::SyntheticConfig cfg;
  cfg.n_channels = 17;
  CHECK_THROWS_AS(ingest::Synthetic{cfg}, Error);
}

}  // TEST_SUITE
