// The rec: ingest source: blocks recorded by a Writer come back out of open_source("rec:...")
// as the same blocks when cut at the recorded size, with a gap in the recording resumed at the
// right sample, a torn tail replayed up to the tear, and damage refused unless damaged=skip.

#include <doctest/doctest.h>

#include "myoflow/ingest/blocks.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/error.hpp"
#include "record_fixture.hpp"
#include "replay_fixture.hpp"

using namespace myoflow;
using test::blocks_of;
using test::check_same;

namespace {

void record_blocks(const std::string& dir, const std::vector<msg::SampleBlock>& blocks, std::uint64_t rotate_bytes = 0) {
  record::WriterConfig cfg;
  cfg.dir = dir;
  cfg.fsync = record::parse_fsync("none");
  cfg.rotate_bytes = rotate_bytes;
  record::Writer w(cfg, {test::block_stream()});
  for (const auto& b : blocks) w.append(0, &b, sizeof b, 0, 0);
}

}  // namespace

TEST_SUITE("record.rec_source") {

TEST_CASE("the bundled test cycle recorded and replayed through rec: gives the same 4760 blocks bit for bit") {
  test::ScratchDir dir("replay");
  auto src = ingest::open_source("bundled:?split=test&cycles=0");
  const auto original = blocks_of(*src, 10);
  REQUIRE(original.size() == 4760);  // 55 s of 10-sample blocks, cut short where the label changes
  record_blocks(dir.path, original, 4 << 20);  // several segments
  REQUIRE(record::list_segments(dir.path).size() > 2);
  auto rec = ingest::open_source("rec:" + dir.path);
  CHECK(rec->info().n_channels == 10);
  CHECK(rec->info().sample_rate_hz == 1000.0);
  CHECK(rec->info().block_samples == 10);
  CHECK(rec->info().n_recordings == 11);
  const auto replayed = blocks_of(*rec, rec->info().block_samples);
  REQUIRE(replayed.size() == original.size());
  for (std::size_t i = 0; i < original.size(); ++i) check_same(replayed[i], original[i]);
}

TEST_CASE("a block missing from the recording resumes its recording at the right sample") {
  test::ScratchDir dir("gap");
  auto src = ingest::open_source("bundled:?split=test&cycles=0&gestures=0,1");
  auto original = blocks_of(*src, 10);
  const std::size_t lost = 30;  // inside the first recording
  REQUIRE(original[lost].hdr.recording_id == original[lost + 1].hdr.recording_id);
  original.erase(original.begin() + static_cast<std::ptrdiff_t>(lost));
  record_blocks(dir.path, original);
  auto rec = ingest::open_source("rec:" + dir.path);
  CHECK(rec->info().n_recordings == 3);  // the first one in two pieces
  const auto replayed = blocks_of(*rec, 10);
  REQUIRE(replayed.size() == original.size());
  for (std::size_t i = 0; i < original.size(); ++i) {
    auto want = original[i];
    want.hdr.seq = i;  // a replay numbers what it publishes
    check_same(replayed[i], want);
  }
}

TEST_CASE("a torn tail is replayed up to the tear, and damage is refused unless damaged=skip") {
  test::ScratchDir dir("torn");
  auto src = ingest::open_source("bundled:?split=test&cycles=0&gestures=0");
  const auto original = blocks_of(*src, 10);
  record_blocks(dir.path, original);
  const std::string path = record::list_segments(dir.path).at(0).path;
  auto bytes = test::file_bytes(path);
  const record::Scan s = record::scan_segment(bytes, path);
  REQUIRE(s.messages.size() == original.size());

  SUBCASE("torn") {
    bytes.resize(s.messages.back().offset + 1000);
    test::write_bytes(path, bytes);
    auto rec = ingest::open_source("rec:" + path);
    const auto replayed = blocks_of(*rec, 10);
    REQUIRE(replayed.size() == original.size() - 1);
    for (std::size_t i = 0; i < replayed.size(); ++i) check_same(replayed[i], original[i]);
  }
  SUBCASE("damaged") {
    bytes[s.messages[5].offset + 500] ^= 4;
    test::write_bytes(path, bytes);
    try {
      ingest::open_source("rec:" + dir.path);
      FAIL("a damaged recording was accepted");
    } catch (const Error& e) {
      CHECK(e.code() == Exit::data);
      CHECK(std::string(e.what()).find(fmt::format("byte {}", s.messages[5].offset)) != std::string::npos);
      CHECK(std::string(e.what()).find("damaged=skip") != std::string::npos);
    }
    auto rec = ingest::open_source("rec:" + dir.path + "?damaged=skip");
    CHECK(blocks_of(*rec, 10).size() == original.size() - 1);
  }
}

TEST_CASE("rec: names the stream to replay when there are several, and refuses one that is not SampleBlocks") {
  test::ScratchDir dir("streams");
  {
    record::WriterConfig cfg;
    cfg.dir = dir.path;
    record::Writer w(cfg, {test::block_stream("raw"), test::block_stream("filtered"),
                           {"features", "FeatureFrame", sizeof(msg::FeatureFrame), msg::schema_version}});
    for (std::uint64_t k = 0; k < 4; ++k) {
      auto b = test::block(k);
      b.first_sample_index = k * 10;
      b.hdr.recording_id = 1;
      w.append(0, &b, sizeof b, 0, 0);
      b.data[0][0] = -1;
      w.append(1, &b, sizeof b, 0, 0);
    }
  }
  CHECK_THROWS_AS(ingest::open_source("rec:" + dir.path), Error);
  CHECK_THROWS_AS(ingest::open_source("rec:" + dir.path + "?topic=features"), Error);
  CHECK_THROWS_AS(ingest::open_source("rec:" + dir.path + "?topic=nothing"), Error);
  CHECK_THROWS_AS(ingest::open_source("rec:" + dir.path + "?topic=raw&channels=3"), Error);
  auto rec = ingest::open_source("rec:" + dir.path + "?topic=filtered");
  const auto r = rec->next();
  REQUIRE(r);
  CHECK(r->n_samples() == 40);
  CHECK(r->at(0, 0) == -1.0f);
  CHECK_THROWS_AS(ingest::open_source("rec:/nonexistent/recording"), Error);
}

}  // TEST_SUITE
