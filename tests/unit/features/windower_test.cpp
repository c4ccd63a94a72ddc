#include "myoflow/features/windower.hpp"

#include <doctest/doctest.h>

#include <vector>

using namespace myoflow::features;

namespace {

struct Seen {
  std::uint64_t k, first;
  std::int32_t label;
  double c0_first, c1_last;
};

// A 2-channel recording: channel 0 holds the sample index, channel 1 minus it.
std::vector<Seen> run(std::uint32_t total, std::uint32_t block, std::uint32_t recording = 0) {
  Windower w({150, 50, 64}, 2, 1000.0);
  std::vector<Seen> seen;
  std::vector<float> buf(2 * 64);
  for (std::uint32_t start = 0; start < total; start += block) {
    const std::uint32_t n = std::min(block, total - start);
    for (std::uint32_t s = 0; s < n; ++s) {
      buf[s] = static_cast<float>(start + s);
      buf[64 + s] = -static_cast<float>(start + s);
    }
    const std::int32_t label = start < 500 ? 3 : 4;  // label changes at sample 500
    w.push(buf.data(), 64, n, recording, start, label, [&](const WindowView& v, const WindowInfo& i) {
      seen.push_back({i.recording_window, i.first_sample, i.label, v.channel(0)[0], v.channel(1)[149]});
    });
  }
  return seen;
}

}  // namespace

TEST_SUITE("features.windower") {

TEST_CASE("a 1000-sample recording gives 18 windows from 50k to 50k+149 whatever the block size") {
  for (std::uint32_t block : {1u, 10u, 50u, 64u}) {
    const auto seen = run(1000, block);
    REQUIRE(seen.size() == (1000 - 150) / 50 + 1);
    for (std::size_t k = 0; k < seen.size(); ++k) {
      CHECK(seen[k].k == k);
      CHECK(seen[k].first == 50 * k);
      CHECK(seen[k].c0_first == static_cast<double>(50 * k));
      CHECK(seen[k].c1_last == -static_cast<double>(50 * k + 149));
    }
  }
}

TEST_CASE("a window takes the label of its centre sample") {
  const auto seen = run(1000, 10);
  // Window k's centre is 50k + 75: label 3 below sample 500, 4 from it on.
  for (const auto& s : seen) CHECK(s.label == (s.first + 75 < 500 ? 3 : 4));
}

TEST_CASE("a recording shorter than a window gives none, and a new recording starts at k = 0") {
  Windower w({150, 50, 64}, 1, 1000.0);
  std::vector<float> buf(64, 1.0f);
  int windows = 0;
  std::uint64_t last_k = 99;
  auto count = [&](const WindowView&, const WindowInfo& i) {
    ++windows;
    last_k = i.recording_window;
  };
  for (std::uint32_t s = 0; s < 140; s += 10) w.push(buf.data(), 64, 10, 1, s, 0, count);
  CHECK(windows == 0);
  for (std::uint32_t s = 0; s < 150; s += 10) w.push(buf.data(), 64, 10, 2, s, 0, count);
  CHECK(windows == 1);
  CHECK(last_k == 0);
}

TEST_CASE("a jump in the samples is reported and restarts the windowing") {
  Windower w({150, 50, 64}, 1, 1000.0);
  std::vector<float> buf(64, 1.0f);
  int windows = 0;
  auto count = [&](const WindowView&, const WindowInfo&) { ++windows; };
  CHECK(w.push(buf.data(), 64, 10, 0, 0, 0, count));
  CHECK_FALSE(w.push(buf.data(), 64, 10, 0, 20, 0, count));  // samples 10..19 are missing
  for (std::uint32_t s = 30; s < 160; s += 10) w.push(buf.data(), 64, 10, 0, s, 0, count);
  CHECK(windows == 0);  // only 140 contiguous samples since the gap
}

}  // TEST_SUITE
