#pragma once
// How a recording becomes SampleBlocks: consecutive blocks of at most `block_samples`, cut
// short where the ground-truth label changes, so each block carries exactly one label and a
// window's centre label is exact downstream. The ingest process and `myoflow extract` both cut
// with this, so online and offline see the same blocks.

#include <algorithm>
#include <cstdint>

#include "myoflow/ingest/recording.hpp"

namespace myoflow::ingest {

/// Calls f(first_sample, n_samples, label) for each block of r, in order.
template <class F> void for_each_block(const Recording& r, std::uint32_t block_samples, F&& f) {
  const std::size_t total = r.n_samples();
  for (std::size_t start = 0; start < total;) {
    const std::int32_t label = r.labels.empty() ? -1 : r.labels[start];
    std::size_t end = std::min(total, start + block_samples);
    if (!r.labels.empty())
      for (std::size_t s = start + 1; s < end; ++s)
        if (r.labels[s] != label) {
          end = s;
          break;
        }
    f(start, static_cast<std::uint32_t>(end - start), label);
    start = end;
  }
}

/// Copies samples [first, first + n) of r into a [channel][sample] block with row stride `stride`.
inline void copy_block(const Recording& r, std::size_t first, std::uint32_t n, float* out, std::size_t stride) noexcept {
  for (std::uint32_t s = 0; s < n; ++s)
    for (std::uint32_t c = 0; c < r.n_channels; ++c) out[c * stride + s] = r.samples[(first + s) * r.n_channels + c];
}

}  // namespace myoflow::ingest
