#pragma once
// Shared by the rec: source test and the record integration test: the blocks the ingest process
// publishes for a source, and the comparison of two such blocks as a replay must reproduce them.

#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "myoflow/ingest/blocks.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::test {

// What the ingest process publishes for a source, but the trace, stream id and times.
inline std::vector<msg::SampleBlock> blocks_of(ingest::Source& src, std::uint32_t block_samples) {
  std::vector<msg::SampleBlock> out;
  std::uint64_t seq = 0;
  while (auto rec = src.next()) {
    ingest::for_each_block(*rec, block_samples, [&](std::size_t first, std::uint32_t n, std::int32_t label) {
      msg::SampleBlock b;
      std::memset(&b, 0, sizeof b);
      b.hdr.schema_version = msg::schema_version;
      b.hdr.stream_id = 1;
      b.hdr.seq = seq++;
      b.hdr.label = label;
      b.hdr.session_id = rec->session_id;
      b.hdr.recording_id = rec->recording_id;
      b.n_channels = rec->n_channels;
      b.n_samples = n;
      b.sample_rate_hz = rec->sample_rate_hz;
      b.first_sample_index = rec->first_sample + first;
      ingest::copy_block(*rec, first, n, &b.data[0][0], msg::max_block_samples);
      out.push_back(b);
    });
  }
  return out;
}

// Equal as ingest publishes them: every field a replay can reproduce, every used sample.
inline void check_same(const msg::SampleBlock& a, const msg::SampleBlock& b) {
  CHECK(a.hdr.seq == b.hdr.seq);
  CHECK(a.hdr.label == b.hdr.label);
  CHECK(a.hdr.session_id == b.hdr.session_id);
  CHECK(a.hdr.recording_id == b.hdr.recording_id);
  CHECK(a.n_channels == b.n_channels);
  CHECK(a.n_samples == b.n_samples);
  CHECK(std::memcmp(&a.sample_rate_hz, &b.sample_rate_hz, sizeof(double)) == 0);
  CHECK(a.first_sample_index == b.first_sample_index);
  for (std::uint32_t c = 0; c < a.n_channels; ++c)
    CHECK(std::memcmp(a.data[c], b.data[c], a.n_samples * sizeof(float)) == 0);
}

}  // namespace myoflow::test
