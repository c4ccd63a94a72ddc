// A SampleBlock recorded packed (only its used rows) decodes to the block with its used samples
// and every field unchanged and zeros elsewhere; a packed payload whose length disagrees with
// its counts is refused, not misread.

#include "myoflow/record/sample_pack.hpp"

#include <doctest/doctest.h>

#include <vector>

#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"
#include "record_fixture.hpp"

using namespace myoflow;
using namespace myoflow::record;

TEST_SUITE("record.sample_pack") {

TEST_CASE("a 10 x 10 block packs into 660 bytes and unpacks to its fields and used samples, zeros elsewhere") {
  const auto b = test::block(7, 10, 10);
  std::vector<unsigned char> buf(sizeof(msg::SampleBlock));
  const std::size_t n = pack_sample_block(b, buf.data());
  CHECK(n == sample_fields_bytes + 10 * 10 * sizeof(float));
  CHECK(n == packed_bytes(b));
  msg::SampleBlock out;
  REQUIRE(unpack_sample_block({buf.data(), n}, out));
  CHECK(std::memcmp(&out, &b, sample_fields_bytes) == 0);
  for (std::uint32_t c = 0; c < msg::max_channels; ++c)
    for (std::uint32_t s = 0; s < msg::max_block_samples; ++s)
      CHECK(out.data[c][s] == (c < 10 && s < 10 ? b.data[c][s] : 0.0f));
  CHECK_FALSE(unpack_sample_block({buf.data(), n - 4}, out));
  CHECK_FALSE(unpack_sample_block({buf.data(), 10}, out));
  auto bad = b;
  bad.n_channels = 99;  // clamped on packing: the stored counts agree with the stored rows
  REQUIRE(unpack_sample_block({buf.data(), pack_sample_block(bad, buf.data())}, out));
  CHECK(out.n_channels == msg::max_channels);
}

TEST_CASE("a packed block written and read back through a segment decodes, and a packed FeatureFrame is refused") {
  test::ScratchDir dir("pack");
  WriterConfig cfg;
  cfg.dir = dir.path;
  const auto b = test::block(3, 8, 64);
  std::vector<unsigned char> buf(sizeof(msg::SampleBlock));
  {
    Writer w(cfg, {test::block_stream(), {"features", "FeatureFrame", sizeof(msg::FeatureFrame), msg::schema_version}});
    const auto n = static_cast<std::uint32_t>(pack_sample_block(b, buf.data()));
    w.append(0, buf.data(), n, 0, 0, flag_packed_rows);
    w.append(1, buf.data(), n, 0, 0, flag_packed_rows);
  }
  const Segment seg = read_segment(list_segments(dir.path).at(0).path);
  REQUIRE(seg.scan.messages.size() == 1);  // the packed FeatureFrame is not a message this reader types
  REQUIRE_FALSE(seg.scan.index_problems.empty());
  msg::SampleBlock out;
  REQUIRE(decode(seg, seg.scan.messages[0], out));
  CHECK(out.hdr.seq == 3);
  CHECK(out.n_samples == 64);
  for (std::uint32_t c = 0; c < 8; ++c) CHECK(std::memcmp(out.data[c], b.data[c], 64 * sizeof(float)) == 0);
}

}  // TEST_SUITE
