// myoflow-record as a process over shared memory: a recording of ingest's raw blocks replays
// through ingest (source rec:) into a second recording that holds the same blocks bit for bit;
// a recorder killed with SIGKILL mid-run leaves a segment whose every record reads back whole
// (a cut in its last record is reported as a torn tail), and its respawn appends a new segment
// that together with the first replays everything it holds.

#include <doctest/doctest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "../unit/record/record_fixture.hpp"
#include "../unit/record/replay_fixture.hpp"
#include "harness.hpp"
#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"

using namespace myoflow;
using myoflow::test::bin;
using myoflow::test::Graph;
using myoflow::test::run_tool;

namespace {

const std::string source = "bundled:?split=test&cycles=0";

// Every recorded SampleBlock of a recording (a segment or a folder), in order.
std::vector<msg::SampleBlock> recorded_blocks(const std::string& path) {
  std::vector<msg::SampleBlock> out;
  for (const auto& f : record::resolve_segments(path)) {
    const record::Segment seg = record::read_segment(f);
    REQUIRE(seg.scan.header_ok);
    CHECK(seg.scan.damage.empty());
    CHECK(seg.scan.index_problems.empty());
    for (const auto& m : seg.scan.messages) {
      msg::SampleBlock b;
      REQUIRE(record::decode(seg, m, b));
      out.push_back(b);
    }
  }
  return out;
}

// What ingest publishes for the bundled source, as the unit tests cut it.
std::vector<msg::SampleBlock> reference() {
  auto src = ingest::open_source(source);
  return test::blocks_of(*src, 10);
}

// Equal as published: what a replay reproduces (test::check_same) and the header fields ingest
// fills the same way in both runs.
void same_published(const msg::SampleBlock& a, const msg::SampleBlock& b) {
  test::check_same(a, b);
  CHECK(a.hdr.schema_version == b.hdr.schema_version);
  CHECK(a.hdr.stream_id == b.hdr.stream_id);
  CHECK(a.hdr.flags == b.hdr.flags);
  CHECK(a.hdr.n_trace == b.hdr.n_trace);
  CHECK(a.hdr.trace[0].stage_id == b.hdr.trace[0].stage_id);
}

std::vector<std::string> lossless(std::vector<std::string> argv, const std::string& port) {
  argv.push_back(port + ".overflow=block");
  argv.push_back(port + ".depth=64");
  return argv;
}

}  // namespace

TEST_SUITE("integration.record") {

TEST_CASE("ingest -> record over shared memory, replayed through ingest rec: -> record again, holds the same raw blocks bit for bit") {
  Graph g("myoflow-record-replay");
  const std::string first = g.dir + "/first", second = g.dir + "/second";
  g.start("record", lossless({bin("myoflow-record"), "stage_id=2", "in0=raw", "dir=" + first, "fsync=interval:100",
                              "rotate_mb=1"}, "in0"));
  g.start("ingest", lossless({bin("myoflow-ingest"), "stage_id=1", "source=" + source, "pace=fast", "out=raw"}, "out"));
  g.finish();
  // The replay: the first recording through ingest's rec: source, recorded again.
  g.start("record2", lossless({bin("myoflow-record"), "stage_id=2", "in0=raw", "dir=" + second}, "in0"));
  g.start("ingest2", lossless({bin("myoflow-ingest"), "stage_id=1", "source=rec:" + first, "pace=fast", "out=raw"}, "out"));
  g.finish();

  const auto want = reference();
  const auto a = recorded_blocks(first), b = recorded_blocks(second);
  CHECK(record::resolve_segments(first).size() > 2);  // rotated by size on the way
  REQUIRE(a.size() == want.size());
  REQUIRE(b.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    test::check_same(a[i], want[i]);  // the recording holds what ingest published
    same_published(b[i], a[i]);       // and its replay publishes exactly that again
  }
  CHECK((a.back().hdr.flags & msg::flag_end_of_stream) != 0);
  for (const auto& f : record::resolve_segments(first)) CHECK(record::read_segment(f).scan.clean());
  const std::string info = run_tool(g.dir, "info", {"record", "info", first});
  CHECK(info.find(fmt::format("raw (SampleBlock): {} messages, seq 0..{}, 0 missing by seq", want.size(), want.size() - 1)) !=
        std::string::npos);
  CHECK(info.find("every record whole, no torn tail") != std::string::npos);
  CHECK(info.find("writer: myoflow-record") != std::string::npos);
  // The export reads back as an npy: source with the same samples.
  run_tool(g.dir, "export", {"record", "export", second, "--out", g.dir + "/export"});
  auto npy = ingest::open_source("npy:" + g.dir + "/export/raw/samples.npy?rate_hz=1000&labels=" + g.dir +
                                 "/export/raw/sample_labels.npy");
  const auto rec = npy->next();
  REQUIRE(rec);
  std::size_t at = 0, differing = 0;
  for (const auto& blk : want)
    for (std::uint32_t s = 0; s < blk.n_samples; ++s, ++at)
      for (std::uint32_t c = 0; c < blk.n_channels; ++c) differing += rec->at(at, c) != blk.data[c][s] ? 1 : 0;
  CHECK(at == rec->n_samples());
  CHECK(differing == 0);
}

TEST_CASE("a recorder killed with SIGKILL mid-run loses nothing it wrote, its cut tail is reported, and its respawn appends") {
  Graph g("myoflow-record-kill");
  const std::string dir = g.dir + "/rec";
  g.start("record", {bin("myoflow-record"), "stage_id=2", "in0=raw", "in0.depth=256", "dir=" + dir, "fsync=every:1",
                     "index_every=16"});
  // 55 s of signal at 4 times real time: the kill falls in the middle.
  g.start("ingest", {bin("myoflow-ingest"), "stage_id=1", "source=" + source, "pace=x4", "out=raw"});
  const std::string seg0 = record::segment_path(dir, "rec", 0);
  std::size_t seen = 0;
  for (int polls = 0; seen < 1000 && polls < 1200; ++polls) {  // a bound on a broken run, not a timing claim
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::filesystem::exists(seg0)) seen = record::read_segment(seg0).scan.messages.size();
  }
  REQUIRE(seen >= 1000);
  g.stages[0].second.signal(SIGKILL);
  REQUIRE(g.stages[0].second.wait(30) == 128 + SIGKILL);

  const auto want = reference();
  {
    const record::Segment seg = record::read_segment(seg0);
    const record::Scan& s = seg.scan;
    CHECK_FALSE(s.trailer);            // killed: never closed
    CHECK(s.damage.empty());           // but nothing written was damaged
    CHECK(s.index_problems.empty());   // and every index record it reached agrees
    CHECK(s.messages.size() >= seen);  // nothing that was on disk before the kill is gone
    if (s.torn) CHECK(s.torn->offset == s.valid_bytes);
    const auto got = recorded_blocks(seg0);
    std::uint64_t prev = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      REQUIRE(got[i].hdr.seq < want.size());
      if (i > 0) CHECK(got[i].hdr.seq > prev);
      prev = got[i].hdr.seq;
      test::check_same(got[i], want[got[i].hdr.seq]);
    }
    // A power cut inside the last record: the reader reports the tear at that record and keeps the rest.
    const auto& last = s.messages.back();
    std::vector<std::uint8_t> cut(seg.bytes.begin(), seg.bytes.begin() + static_cast<std::ptrdiff_t>(last.offset + record::record_bytes(last.payload_bytes) / 2));
    test::write_bytes(g.dir + "/cut.myorec", cut);
    const record::Scan t = record::read_segment(g.dir + "/cut.myorec").scan;
    REQUIRE(t.torn);
    CHECK(t.torn->offset == last.offset);
    CHECK(t.messages.size() == s.messages.size() - 1);
    const std::string info = run_tool(g.dir, "info-cut", {"record", "info", g.dir + "/cut.myorec"});
    CHECK(info.find(fmt::format("TORN TAIL: {}/cut.myorec: byte {}: torn tail", g.dir, last.offset)) != std::string::npos);
  }

  // Respawned on the same folder: a new segment, to the end of the stream.
  g.start("record_again", {bin("myoflow-record"), "stage_id=2", "in0=raw", "in0.depth=256", "dir=" + dir,
                           "fsync=every:1", "index_every=16"});
  g.stages.erase(g.stages.begin());  // the killed one is reaped
  g.finish();
  const auto files = record::list_segments(dir);
  REQUIRE(files.size() == 2);
  const record::Segment seg1 = record::read_segment(files[1].path);
  CHECK(seg1.scan.clean());
  const auto first = recorded_blocks(files[0].path), again = recorded_blocks(files[1].path);
  REQUIRE_FALSE(again.empty());
  CHECK(again.front().hdr.seq > first.back().hdr.seq);
  CHECK(again.back().hdr.seq == want.size() - 1);
  CHECK((again.back().hdr.flags & msg::flag_end_of_stream) != 0);
  std::uint64_t holes = 0;
  for (std::size_t i = 0; i < again.size(); ++i) {
    test::check_same(again[i], want[again[i].hdr.seq]);
    if (i > 0) holes += again[i].hdr.seq - again[i - 1].hdr.seq - 1;
  }
  REQUIRE(seg1.scan.trailer);
  // The respawned recorder counts the gap before its first block too (its first seq is not 0).
  CHECK(seg1.scan.trailer->streams[0].input_gaps >= holes);

  // The folder replays through rec:: both segments, the lost stretch as a resumed recording.
  const std::string replay = g.dir + "/replay";
  g.start("record3", lossless({bin("myoflow-record"), "stage_id=2", "in0=raw", "dir=" + replay}, "in0"));
  g.start("ingest3", lossless({bin("myoflow-ingest"), "stage_id=1", "source=rec:" + dir, "pace=fast", "out=raw"}, "out"));
  g.finish();
  const auto replayed = recorded_blocks(replay);
  REQUIRE(replayed.size() == first.size() + again.size());
  for (std::size_t i = 0; i < replayed.size(); ++i) {
    msg::SampleBlock expected = i < first.size() ? first[i] : again[i - first.size()];
    expected.hdr.seq = i;  // a replay numbers what it publishes
    test::check_same(replayed[i], expected);
  }
}

}  // TEST_SUITE
