#include "myoflow/ingest/synthetic.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;

namespace {
double channel_rms(const msg::SampleBlock& b, std::uint32_t c) {
  double s = 0;
  for (std::uint32_t i = 0; i < b.n_samples; ++i) s += static_cast<double>(b.data[c][i]) * static_cast<double>(b.data[c][i]);
  return std::sqrt(s / b.n_samples);
}

// RMS of channel c over samples [from, to) of a recording.
double rms(const ingest::Recording& r, std::size_t from, std::size_t to, std::uint32_t c) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += static_cast<double>(r.at(i, c)) * static_cast<double>(r.at(i, c));
  return std::sqrt(s / static_cast<double>(to - from));
}

std::uint32_t loudest(const std::vector<float>& v) {
  return static_cast<std::uint32_t>(std::max_element(v.begin(), v.end()) - v.begin());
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

TEST_CASE("generate() continues the same stream as fill() and gives per-sample labels") {
  ingest::SyntheticConfig cfg;
  cfg.gesture_s = 0.01;  // 10 samples per gesture
  ingest::Synthetic a(cfg), b(cfg);
  msg::SampleBlock blk{};
  a.fill(blk, 25);
  std::vector<float> out(25 * 10);
  std::vector<std::int32_t> labels(25);
  b.generate(out.data(), labels.data(), 25);
  for (std::uint32_t s = 0; s < 25; ++s) {
    CHECK(labels[s] == static_cast<std::int32_t>(s / 10));
    for (std::uint32_t c = 0; c < 10; ++c) CHECK(out[s * 10 + c] == blk.data[c][s]);
  }
}

TEST_CASE("a transition moves each channel from the previous gesture's amplitude to the next along 0.5 s") {
  ingest::SyntheticConfig cfg;
  cfg.n_channels = 8;
  cfg.n_gestures = 4;
  cfg.gesture_s = 1.0;
  cfg.transition_s = 0.5;  // slots of 1.5 s: 0.5 s moving, 1 s held
  ingest::Synthetic s(cfg);
  const auto r = s.record(4500, "t");
  // Labels change at the start of each slot (when the new gesture is asked for).
  CHECK(r.labels[1499] == 0);
  CHECK(r.labels[1500] == 1);
  CHECK(r.labels[2999] == 1);
  CHECK(r.labels[3000] == 2);
  // Gesture 1 centres on channel 2, gesture 2 on channel 4. Through the 1 -> 2 transition
  // [3000, 3500) channel 4 grows and channel 2 fades; its middle lies between the two patterns.
  const auto p1 = s.pattern(1), p2 = s.pattern(2);
  CHECK(loudest(p1) == 2);
  CHECK(loudest(p2) == 4);
  const double early4 = rms(r, 3000, 3100, 4), late4 = rms(r, 3400, 3500, 4), held4 = rms(r, 3600, 4500, 4);
  const double early2 = rms(r, 3000, 3100, 2), late2 = rms(r, 3400, 3500, 2);
  CHECK(early4 < 0.6 * late4);
  CHECK(late2 < 0.6 * early2);
  CHECK(held4 == doctest::Approx(static_cast<double>(p2[4])).epsilon(0.25));
  const double mid4 = rms(r, 3200, 3300, 4);
  CHECK(mid4 > static_cast<double>(p1[4]));
  CHECK(mid4 < static_cast<double>(p2[4]));
}

TEST_CASE("electrode shift rotates the channel pattern by day x shift channels") {
  ingest::SyntheticConfig cfg;
  cfg.n_channels = 8;
  cfg.n_gestures = 4;
  cfg.shift_channels = 2.0;
  ingest::Synthetic day0(cfg);
  cfg.day = 1;
  ingest::Synthetic day1(cfg);
  for (std::uint32_t g = 0; g < 4; ++g) {
    const auto a = day0.pattern(g), b = day1.pattern(g);
    for (std::uint32_t c = 0; c < 8; ++c) CHECK(static_cast<double>(b[(c + 2) % 8]) == doctest::Approx(static_cast<double>(a[c])).epsilon(1e-6));
  }
  // A fractional shift moves the peak between electrodes: day 3 at 0.5 ch/day peaks 1.5 channels on.
  cfg.shift_channels = 0.5;
  cfg.day = 3;
  const auto p = ingest::Synthetic(cfg).pattern(1);  // day 0 peak at channel 2
  CHECK(static_cast<double>(p[3]) == doctest::Approx(static_cast<double>(p[4])).epsilon(1e-5));
  CHECK(p[3] > p[2]);
  // And the signal follows: the loudest channel of gesture 1 on day 1 of the integer shift is 4.
  cfg.shift_channels = 2.0;
  cfg.day = 1;
  cfg.gesture_s = 1.0;
  ingest::Synthetic s(cfg);
  const auto r = s.record(2000, "s");
  std::vector<float> measured(8);
  for (std::uint32_t c = 0; c < 8; ++c) measured[c] = static_cast<float>(rms(r, 1200, 2000, c));
  CHECK(loudest(measured) == 4);
}

TEST_CASE("gain drift: day 0 is the reference, later days scale each channel by a seeded random walk") {
  ingest::SyntheticConfig cfg;
  cfg.n_channels = 16;
  cfg.drift = 0.2;
  const auto ref = ingest::Synthetic(cfg).pattern(3);
  ingest::SyntheticConfig no_drift = cfg;
  no_drift.drift = 0;
  CHECK(ref == ingest::Synthetic(no_drift).pattern(3));
  cfg.day = 4;
  const auto d4 = ingest::Synthetic(cfg).pattern(3);
  CHECK(d4 == ingest::Synthetic(cfg).pattern(3));  // seeded
  std::set<float> ratios;
  for (std::uint32_t c = 0; c < 16; ++c) {
    const double lr = std::log(static_cast<double>(d4[c]) / static_cast<double>(ref[c]));
    CHECK(std::abs(lr) < 0.2 * 6 * 2);  // 6 sigma of a 4-step walk (sigma 0.2 * 2)
    ratios.insert(d4[c] / ref[c]);
  }
  CHECK(ratios.size() > 8);  // per channel, not one common factor
  // The gains of every gesture on a day share the per-channel factor.
  const auto d4g5 = ingest::Synthetic(cfg).pattern(5);
  const auto ref5 = ingest::Synthetic(no_drift).pattern(5);
  for (std::uint32_t c = 0; c < 16; ++c)
    CHECK(static_cast<double>(d4g5[c] / ref5[c]) == doctest::Approx(static_cast<double>(d4[c] / ref[c])).epsilon(1e-5));
  cfg.seed = 2;
  CHECK(ingest::Synthetic(cfg).pattern(3) != d4);
}

TEST_CASE("shuffled plays every gesture once per cycle in a seeded order") {
  ingest::SyntheticConfig cfg;
  cfg.n_gestures = 6;
  cfg.gesture_s = 0.01;
  cfg.shuffled = true;
  auto labels = [](const ingest::SyntheticConfig& c) { return ingest::Synthetic(c).record(600, "x").labels; };
  const auto a = labels(cfg);
  CHECK(a == labels(cfg));
  bool differs_from_protocol = false;
  for (std::size_t cycle = 0; cycle < 10; ++cycle) {
    std::set<std::int32_t> seen;
    for (std::size_t slot = 0; slot < 6; ++slot) {
      const auto l = a[(cycle * 6 + slot) * 10];
      seen.insert(l);
      differs_from_protocol |= l != static_cast<std::int32_t>(slot);
      for (std::size_t i = 1; i < 10; ++i) CHECK(a[(cycle * 6 + slot) * 10 + i] == l);
    }
    CHECK(seen.size() == 6);
  }
  CHECK(differs_from_protocol);
  cfg.seed = 3;
  CHECK(labels(cfg) != a);
}

TEST_CASE("synthetic: yields one recording per day with session_id = day") {
  auto src = ingest::open_source(
      "synthetic:?channels=4&rate_hz=200&gestures=3&gesture_s=0.5&transition_s=0.25&days=3&day=2&shift=1&drift=0.1");
  CHECK(src->info().n_channels == 4);
  CHECK(src->info().sample_rate_hz == 200.0);
  const auto recs = ingest::read_all(*src);
  REQUIRE(recs.size() == 3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    CHECK(recs[i].session_id == 2 + i);
    CHECK(recs[i].recording_id == 1000 * (2 + i));
    CHECK(recs[i].n_samples() == 3 * 150);  // one pass: 3 gestures x (0.5 + 0.25) s x 200 Hz
    CHECK(recs[i].origin.starts_with("synthetic:?channels=4&rate_hz=200"));
  }
  CHECK(recs[0].samples != recs[1].samples);
  CHECK(ingest::read_all(*ingest::open_source("synthetic:?duration_s=0.5"))[0].n_samples() == 500);
}

TEST_CASE("a gesture shorter than a sample and other impossible settings are refused") {
  using myoflow::test::error_message;
  using myoflow::test::has;
  ingest::SyntheticConfig cfg;
  cfg.gesture_s = 0.0001;  // 0.1 samples at 1000 Hz: once a division by zero
  CHECK(has(error_message(Exit::usage, [&] { ingest::Synthetic{cfg}; }), "shorter than one sample"));
  cfg = {};
  cfg.transition_s = -1;
  CHECK_THROWS_AS(ingest::Synthetic{cfg}, Error);
  cfg = {};
  cfg.drift = -0.1;
  CHECK_THROWS_AS(ingest::Synthetic{cfg}, Error);
  CHECK(has(error_message(Exit::usage, [] { ingest::open_source("synthetic:?days=0"); }), "days=0"));
  CHECK(has(error_message(Exit::usage, [] { ingest::open_source("synthetic:?order=shuffled-all"); }), "order="));
  CHECK(has(error_message(Exit::usage, [] { ingest::open_source("synthetic:?duration_s=-1"); }), "duration_s"));
}

}  // TEST_SUITE
