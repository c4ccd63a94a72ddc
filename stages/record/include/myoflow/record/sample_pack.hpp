#pragma once
// A SampleBlock as recorded: its fields up to `data`, then only the used part of data — the
// n_channels rows of n_samples floats, back to back — marked by flag_packed_rows in the record
// head (docs/record.md). At 10 channels x 10 samples that is 660 bytes instead of 4360: what
// the pool held beyond the used samples is not data. Unpacking zero-fills the rest, so a
// decoded block is a pure function of what was recorded. No allocation.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "myoflow/schemas.hpp"

namespace myoflow::record {

inline constexpr std::uint16_t flag_packed_rows = 1;  // RecordHead.flags
inline constexpr std::size_t sample_fields_bytes = offsetof(msg::SampleBlock, data);

/// Bytes pack_sample_block() writes for b (its counts clamped to the array bounds).
inline std::size_t packed_bytes(const msg::SampleBlock& b) noexcept {
  return sample_fields_bytes + std::size_t{std::min(b.n_channels, msg::max_channels)} *
                                   std::min(b.n_samples, msg::max_block_samples) * sizeof(float);
}

/// Writes b packed into out (at least sizeof(msg::SampleBlock) bytes); returns the bytes written.
inline std::size_t pack_sample_block(const msg::SampleBlock& b, unsigned char* out) noexcept {
  const std::uint32_t nc = std::min(b.n_channels, msg::max_channels), ns = std::min(b.n_samples, msg::max_block_samples);
  msg::SampleBlock clamped;  // the counts as stored agree with the rows stored
  std::memcpy(&clamped, &b, sample_fields_bytes);
  clamped.n_channels = nc;
  clamped.n_samples = ns;
  std::memcpy(out, &clamped, sample_fields_bytes);
  unsigned char* p = out + sample_fields_bytes;
  for (std::uint32_t c = 0; c < nc; ++c, p += ns * sizeof(float)) std::memcpy(p, b.data[c], ns * sizeof(float));
  return static_cast<std::size_t>(p - out);
}

/// Reads a packed payload into out; false (out unspecified) if its length disagrees with its counts.
inline bool unpack_sample_block(std::span<const std::uint8_t> payload, msg::SampleBlock& out) noexcept {
  if (payload.size() < sample_fields_bytes) return false;
  std::memset(&out, 0, sizeof out);
  std::memcpy(&out, payload.data(), sample_fields_bytes);
  if (out.n_channels > msg::max_channels || out.n_samples > msg::max_block_samples ||
      payload.size() != packed_bytes(out))
    return false;
  const std::uint8_t* p = payload.data() + sample_fields_bytes;
  for (std::uint32_t c = 0; c < out.n_channels; ++c, p += out.n_samples * sizeof(float))
    std::memcpy(out.data[c], p, out.n_samples * sizeof(float));
  return true;
}

}  // namespace myoflow::record
