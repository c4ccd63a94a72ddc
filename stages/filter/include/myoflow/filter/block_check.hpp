#pragma once
// What the filter and features stages check of every SampleBlock before computing on it, so that
// a bad block is refused (counted on the input port as a refused message, logged) instead of
// poisoning a filter's state or a window: one NaN in an IIR filter's state makes every later
// output NaN. docs/reliability.md ("Bad input") lists what each stage does with what.
//
//   if (const auto c = filter::check_block(*b); !c.ok()) { in.refuse(); log once: describe(c, *b) }
//
// Checked: n_channels in 1..MAX_CHANNELS, n_samples in 0..MAX_BLOCK_SAMPLES (0: nothing to do,
// e.g. an end-of-stream marker), sample_rate_hz finite and > 0, and every used sample finite.
// Plain functions, no state, no allocation (describe() aside); thread-safe.

#include <cstdint>
#include <string>
#include <string_view>

#include "myoflow/schemas.hpp"

namespace myoflow::filter {

enum class BlockFault : std::uint8_t { none, channels, samples, rate, non_finite };
std::string_view nick(BlockFault f) noexcept;  // "channels", "samples", "rate", "non-finite"

struct BlockCheck {
  BlockFault fault = BlockFault::none;
  std::uint32_t channel = 0, sample = 0;  // non_finite: where the first such value is
  bool ok() const noexcept { return fault == BlockFault::none; }
};

BlockCheck check_block(const msg::SampleBlock& b) noexcept;

/// Whether every used value of data[channel][sample] (n_channels x n_samples, rows of stride) is
/// finite; if not, *channel and *sample say where the first is. For a stage's output too: a finite
/// but huge input can overflow float32 in a filter.
bool all_finite(const float* data, std::size_t stride, std::uint32_t n_channels, std::uint32_t n_samples,
                std::uint32_t* channel = nullptr, std::uint32_t* sample = nullptr) noexcept;

/// One line for the log: the block (stream, seq, recording, first sample) and what is wrong with it.
std::string describe(const BlockCheck& c, const msg::SampleBlock& b);

}  // namespace myoflow::filter
