#include "myoflow/filter/block_check.hpp"

#include <cmath>

#include <fmt/format.h>

namespace myoflow::filter {

std::string_view nick(BlockFault f) noexcept {
  switch (f) {
    case BlockFault::none: return "none";
    case BlockFault::channels: return "channels";
    case BlockFault::samples: return "samples";
    case BlockFault::rate: return "rate";
    case BlockFault::non_finite: return "non-finite";
  }
  return "?";
}

bool all_finite(const float* data, std::size_t stride, std::uint32_t n_channels, std::uint32_t n_samples,
                std::uint32_t* channel, std::uint32_t* sample) noexcept {
  for (std::uint32_t c = 0; c < n_channels; ++c)
    for (std::uint32_t s = 0; s < n_samples; ++s)
      if (!std::isfinite(data[c * stride + s])) {
        if (channel != nullptr) *channel = c;
        if (sample != nullptr) *sample = s;
        return false;
      }
  return true;
}

BlockCheck check_block(const msg::SampleBlock& b) noexcept {
  BlockCheck r;
  if (b.n_channels < 1 || b.n_channels > msg::max_channels) r.fault = BlockFault::channels;
  else if (b.n_samples > msg::max_block_samples) r.fault = BlockFault::samples;
  else if (!(b.sample_rate_hz > 0.0 && std::isfinite(b.sample_rate_hz))) r.fault = BlockFault::rate;
  else if (!all_finite(&b.data[0][0], msg::max_block_samples, b.n_channels, b.n_samples, &r.channel, &r.sample))
    r.fault = BlockFault::non_finite;
  return r;
}

std::string describe(const BlockCheck& c, const msg::SampleBlock& b) {
  const std::string where = fmt::format("block seq {} of stream {} (recording {}, samples from {})", b.hdr.seq,
                                        b.hdr.stream_id, b.hdr.recording_id, b.first_sample_index);
  switch (c.fault) {
    case BlockFault::none: return where + ": no fault";
    case BlockFault::channels:
      return fmt::format("{}: {} channels, outside 1..{}", where, b.n_channels, msg::max_channels);
    case BlockFault::samples:
      return fmt::format("{}: {} samples, more than a block holds ({})", where, b.n_samples, msg::max_block_samples);
    case BlockFault::rate: return fmt::format("{}: sample rate {} Hz is not a positive number", where, b.sample_rate_hz);
    case BlockFault::non_finite:
      return fmt::format("{}: sample {} of channel {} is {}", where, c.sample, c.channel,
                         static_cast<double>(b.data[c.channel][c.sample]));
  }
  return where;
}

}  // namespace myoflow::filter
