// The filter stage's handling of its stream (BlockFilter, block_check.hpp): bad blocks are
// refused and never reach the output or the state; format changes redesign; discontinuities
// reset. Each claim is checked on the samples that come out.

#include <cmath>
#include <limits>

#include <doctest/doctest.h>

#include "myoflow/filter/block_filter.hpp"
#include "myoflow/filter/butterworth.hpp"

using namespace myoflow;
using namespace myoflow::filter;

namespace {

// A block of n samples of a 37 Hz sine on every channel, continuing sample `first` of its stream.
msg::SampleBlock sine_block(std::uint32_t channels, double rate_hz, std::uint64_t first, std::uint32_t n = 64,
                            std::uint64_t seq = 0) {
  msg::SampleBlock b{};
  b.hdr.schema_version = msg::schema_version;
  b.hdr.seq = seq;
  b.hdr.stream_id = 1;
  b.n_channels = channels;
  b.n_samples = n;
  b.sample_rate_hz = rate_hz;
  b.first_sample_index = first;
  for (std::uint32_t c = 0; c < channels; ++c)
    for (std::uint32_t s = 0; s < n; ++s)
      b.data[c][s] = static_cast<float>(100.0 * std::sin(2 * M_PI * 37.0 * static_cast<double>(first + s) / rate_hz + c));
  return b;
}

BlockFilter::Design bandpass() {
  return [](double rate_hz) { return butterworth_bandpass_sos(BandpassConfig{20.0, 450.0, 4}, rate_hz); };
}

bool output_finite(const msg::SampleBlock& o) {
  return all_finite(&o.data[0][0], msg::max_block_samples, o.n_channels, o.n_samples);
}

}  // namespace

TEST_SUITE("filter.block_filter") {

TEST_CASE("check_block names each fault: channels 0 and 17, 65 samples, rate 0 and NaN, a NaN or Inf sample") {
  CHECK(check_block(sine_block(4, 1000, 0)).ok());
  auto b = sine_block(4, 1000, 0);
  b.n_channels = 0;
  CHECK(check_block(b).fault == BlockFault::channels);
  b.n_channels = msg::max_channels + 1;
  CHECK(check_block(b).fault == BlockFault::channels);
  b = sine_block(4, 1000, 0);
  b.n_samples = msg::max_block_samples + 1;
  CHECK(check_block(b).fault == BlockFault::samples);
  b = sine_block(4, 1000, 0);
  b.sample_rate_hz = 0;
  CHECK(check_block(b).fault == BlockFault::rate);
  b.sample_rate_hz = std::numeric_limits<double>::quiet_NaN();
  CHECK(check_block(b).fault == BlockFault::rate);
  b = sine_block(4, 1000, 0);
  b.data[2][17] = std::numeric_limits<float>::quiet_NaN();
  const auto c = check_block(b);
  CHECK(c.fault == BlockFault::non_finite);
  CHECK(c.channel == 2);
  CHECK(c.sample == 17);
  CHECK(describe(c, b).find("sample 17 of channel 2 is nan") != std::string::npos);
  b.data[2][17] = std::numeric_limits<float>::infinity();
  CHECK(check_block(b).fault == BlockFault::non_finite);
  // A NaN beyond n_samples is not data: not looked at.
  b = sine_block(4, 1000, 0, 10);
  b.data[0][20] = std::numeric_limits<float>::quiet_NaN();
  CHECK(check_block(b).ok());
}

TEST_CASE("a block with a NaN sample is refused, and the blocks after it come out finite and as from a fresh filter") {
  BlockFilter bf(bandpass());
  msg::SampleBlock out{};
  REQUIRE(bf.process(sine_block(3, 1000, 0), 0, out).outcome == BlockFilter::Outcome::filtered);
  auto bad = sine_block(3, 1000, 64);
  bad.data[1][5] = std::numeric_limits<float>::quiet_NaN();
  const auto r = bf.process(bad, 0, out);
  CHECK(r.outcome == BlockFilter::Outcome::refused);
  CHECK(r.fault == BlockFault::non_finite);
  CHECK(bf.refused() == 1);
  // The next block continues the stream's numbering, but not the filter's state.
  const auto next = sine_block(3, 1000, 128);
  const auto r2 = bf.process(next, 0, out);
  CHECK(r2.outcome == BlockFilter::Outcome::filtered);
  CHECK(r2.reset);
  CHECK(output_finite(out));
  BlockFilter fresh(bandpass());
  msg::SampleBlock expected{};
  fresh.process(next, 0, expected);
  for (std::uint32_t c = 0; c < 3; ++c)
    for (std::uint32_t s = 0; s < 64; ++s) CHECK(out.data[c][s] == expected.data[c][s]);
}

TEST_CASE("a finite input of 1e38 that overflows float32 once filtered (gain 10) is refused, not passed on as Inf") {
  // One section y = 10 x: 1e38 comes out as 1e39, beyond float32.
  BlockFilter bf([](double) { return Sos{{{10.0, 0.0, 0.0, 1.0, 0.0, 0.0}}}; });
  msg::SampleBlock out{};
  auto b = sine_block(2, 1000, 0);
  b.data[0][9] = 1e38f;
  const auto r = bf.process(b, 0, out);
  CHECK(r.outcome == BlockFilter::Outcome::refused);
  CHECK(r.fault == BlockFault::non_finite);
  CHECK(r.reason.find("not finite") != std::string::npos);
  CHECK(bf.process(sine_block(2, 1000, 64), 0, out).outcome == BlockFilter::Outcome::filtered);
  CHECK(output_finite(out));
}

TEST_CASE("a channel-count change from 4 to 8 mid-stream redesigns the filter and is counted") {
  BlockFilter bf(bandpass());
  msg::SampleBlock out{};
  bf.process(sine_block(4, 1000, 0), 0, out);
  const auto r = bf.process(sine_block(8, 1000, 64), 0, out);
  CHECK(r.outcome == BlockFilter::Outcome::filtered);
  CHECK(r.redesigned);
  CHECK(bf.redesigns() == 1);
  CHECK(out.n_channels == 8);
  CHECK(output_finite(out));
}

TEST_CASE("a rate change to one the band does not fit (450 Hz edge at 800 Hz) is refused until the rate comes back") {
  BlockFilter bf(bandpass());
  msg::SampleBlock out{};
  bf.process(sine_block(2, 1000, 0), 0, out);
  const auto r = bf.process(sine_block(2, 800, 64), 0, out);
  CHECK(r.outcome == BlockFilter::Outcome::refused);
  CHECK(r.fault == BlockFault::rate);
  CHECK(r.reason.find("800 Hz cannot be filtered") != std::string::npos);
  CHECK(bf.process(sine_block(2, 800, 128), 0, out).outcome == BlockFilter::Outcome::refused);
  CHECK(bf.refused() == 2);
  const auto back = bf.process(sine_block(2, 1000, 192), 0, out);
  CHECK(back.outcome == BlockFilter::Outcome::filtered);
  CHECK(back.redesigned);
  CHECK(out.sample_rate_hz == 1000);
}

TEST_CASE("a seq gap, a jump in first_sample_index or a new recording resets the state, a continuing block does not") {
  BlockFilter bf(bandpass());
  msg::SampleBlock out{};
  bf.process(sine_block(2, 1000, 0), 0, out);
  CHECK_FALSE(bf.process(sine_block(2, 1000, 64), 0, out).reset);
  CHECK(bf.process(sine_block(2, 1000, 128), 1, out).reset);   // the input counted a gap
  CHECK(bf.process(sine_block(2, 1000, 1000), 1, out).reset);  // samples skipped
  auto other = sine_block(2, 1000, 1064);
  other.hdr.recording_id = 7;
  CHECK(bf.process(other, 1, out).reset);
  CHECK(bf.resets() == 3);
}

TEST_CASE("a block claiming 65 samples or 17 channels is refused, not clamped") {
  BlockFilter bf(bandpass());
  msg::SampleBlock out{};
  auto b = sine_block(2, 1000, 0);
  b.n_samples = 65;
  CHECK(bf.process(b, 0, out).fault == BlockFault::samples);
  b = sine_block(2, 1000, 0);
  b.n_channels = 17;
  CHECK(bf.process(b, 0, out).fault == BlockFault::channels);
  CHECK(bf.refused() == 2);
}

}  // TEST_SUITE
