// The recording writer: what it writes reads back bit for bit, the index lists every message,
// segments rotate by size and by time, fsync follows its policy, and a new writer never
// overwrites an old segment.

#include "myoflow/record/writer.hpp"

#include <doctest/doctest.h>

#include <signal.h>
#include <sys/resource.h>

#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "record_fixture.hpp"

// Every operator new in this binary is counted (allocation_counter_test.cpp).
long model_test_allocations() noexcept;

using namespace myoflow;
using namespace myoflow::record;
using test::block;

namespace {

msg::FeatureFrame frame(std::uint64_t k, std::uint32_t n_values) {
  msg::FeatureFrame f;
  std::memset(&f, 0, sizeof f);
  f.hdr.seq = k;
  f.hdr.label = 2;
  f.window_index = k;
  f.feature_set = 7;
  f.n_dims = 1;
  f.dims[0] = n_values;
  f.n_values = n_values;
  for (std::uint32_t i = 0; i < n_values; ++i) f.values[i] = static_cast<float>(k * 1000 + i);
  return f;
}

}  // namespace

TEST_SUITE("record.writer") {

TEST_CASE("two streams written and read back are bit-identical, the used prefix of a FeatureFrame with zeros after it") {
  test::ScratchDir dir("roundtrip");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  cfg.index_every = 7;
  cfg.text = "graph: test\n";
  std::vector<msg::SampleBlock> blocks;
  std::vector<msg::FeatureFrame> frames;
  {
    Writer w(cfg, {test::block_stream(), {"features", "FeatureFrame", sizeof(msg::FeatureFrame), msg::schema_version}});
    for (std::uint64_t k = 0; k < 40; ++k) {
      blocks.push_back(block(k));
      w.append(0, &blocks.back(), sizeof(msg::SampleBlock), 1000 + static_cast<std::int64_t>(k), 0);
      if (k % 4 == 0) {
        frames.push_back(frame(k / 4, 60));
        const std::uint32_t used = offsetof(msg::FeatureFrame, values) + 60 * sizeof(float);
        w.append(1, &frames.back(), used, 2000, 0);
      }
    }
    w.close();
    CHECK(w.stats().messages == 50);
    CHECK(w.stats().segments == 1);
  }
  const auto files = list_segments(dir.path);
  REQUIRE(files.size() == 1);
  CHECK(files[0].segment == 0);
  const Segment seg = read_segment(files[0].path);
  const Scan& s = seg.scan;
  CHECK(s.clean());
  CHECK(s.header.text == "graph: test\n");
  REQUIRE(s.header.streams.size() == 2);
  CHECK(s.header.streams[1].topic == "features");
  CHECK(s.header.streams[1].type == "FeatureFrame");
  REQUIRE(s.messages.size() == 50);
  CHECK(s.indexed_messages == 50);
  CHECK(s.index_records == 8);  // 7 full ones of 7 and the last one at close
  std::size_t nb = 0, nf = 0;
  for (const auto& m : s.messages) {
    if (m.stream == 0) {
      msg::SampleBlock b;
      REQUIRE(decode(seg, m, b));
      CHECK(std::memcmp(&b, &blocks[nb], sizeof b) == 0);
      CHECK(m.seq == nb);
      ++nb;
    } else {
      msg::FeatureFrame f;
      msg::SampleBlock wrong;
      CHECK_FALSE(decode(seg, m, wrong));
      REQUIRE(decode(seg, m, f));
      CHECK(std::memcmp(&f, &frames[nf], sizeof f) == 0);  // frame() zeroed what was not stored
      ++nf;
    }
  }
  CHECK(nb == 40);
  CHECK(nf == 10);
  REQUIRE(s.trailer);
  CHECK(s.trailer->n_messages == 50);
  CHECK(s.trailer->streams[0].messages == 40);
}

TEST_CASE("segments rotate before they pass rotate_bytes, each one whole with its own header") {
  test::ScratchDir dir("rotate-size");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  cfg.rotate_bytes = 64 * 1024;
  {
    Writer w(cfg, {test::block_stream()});
    for (std::uint64_t k = 0; k < 100; ++k) {
      const auto b = block(k);
      w.append(0, &b, sizeof b, 0, 0);
    }
  }
  const auto files = list_segments(dir.path);
  CHECK(files.size() >= 7);  // 14 blocks of 4.4 KiB fit in 64 KiB
  std::uint64_t next = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    CHECK(files[i].segment == i);
    const auto size = std::filesystem::file_size(files[i].path);
    CHECK(size <= 64 * 1024);
    if (i + 1 < files.size()) CHECK(size + record_bytes(sizeof(msg::SampleBlock)) > 64 * 1024);  // it was full
    const Segment seg = read_segment(files[i].path);
    CHECK(seg.scan.clean());
    CHECK(seg.scan.header.segment == i);
    CHECK(seg.scan.header.first_message == next);
    REQUIRE(seg.scan.trailer);
    CHECK(seg.scan.trailer->reason == (i + 1 < files.size() ? CloseReason::rotate_size : CloseReason::close));
    for (const auto& m : seg.scan.messages) CHECK(m.seq == next++);
  }
  CHECK(next == 100);
}

TEST_CASE("segments rotate by time, on the clock the caller passes, and tick() rotates a quiet segment") {
  test::ScratchDir dir("rotate-time");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  cfg.rotate_s = 10;
  const std::int64_t s = 1'000'000'000;
  {
    Writer w(cfg, {test::block_stream()});
    const auto t0 = runtime::now_ns();
    for (std::uint64_t k = 0; k < 30; ++k) {  // one message a second: 10 per segment
      const auto b = block(k);
      w.append(0, &b, sizeof b, 0, t0 + static_cast<std::int64_t>(k) * s);
    }
    w.tick(t0 + 45 * s);  // the third segment has been open for 25 s
    CHECK(w.stats().segments == 4);
  }
  const auto files = list_segments(dir.path);
  REQUIRE(files.size() == 4);
  for (std::size_t i = 0; i < 3; ++i) {
    const Segment seg = read_segment(files[i].path);
    CHECK(seg.scan.messages.size() == 10);
    REQUIRE(seg.scan.trailer);
    CHECK(seg.scan.trailer->reason == CloseReason::rotate_time);
  }
  CHECK(read_segment(files[3].path).scan.messages.empty());
}

TEST_CASE("fsync policies parse, and every:3 syncs after every third message and at close") {
  CHECK(parse_fsync("none").mode == FsyncPolicy::Mode::none);
  CHECK(parse_fsync("every:3").every == 3);
  CHECK(parse_fsync("interval:50").interval_ns == 50'000'000);
  CHECK(format_fsync(parse_fsync("interval:50")) == "interval:50");
  for (const char* bad : {"", "always", "every:", "every:0", "every:x", "interval:-1", "interval:0", "every:3ms"})
    CHECK_THROWS_AS(parse_fsync(bad), Error);

  test::ScratchDir dir("fsync");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("every:3");
  Writer w(cfg, {test::block_stream()});
  for (std::uint64_t k = 0; k < 10; ++k) {
    const auto b = block(k);
    w.append(0, &b, sizeof b, 0, 0);
    CHECK(w.stats().synced_messages == (k + 1) / 3 * 3);
  }
  CHECK(w.stats().syncs == 3);
  w.close();
  CHECK(w.stats().syncs == 4);
  CHECK(w.stats().synced_messages == 10);
}

TEST_CASE("interval:100 syncs at the first append or tick 100 ms after the last sync") {
  test::ScratchDir dir("interval");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("interval:100");
  Writer w(cfg, {test::block_stream()});
  const std::int64_t ms = 1'000'000, t0 = runtime::now_ns() + 1000 * ms;  // later than the writer's start
  const auto b = block(0);
  w.append(0, &b, sizeof b, 0, t0);
  CHECK(w.stats().syncs == 1);   // the writer opened before t0 - 100 ms
  w.append(0, &b, sizeof b, 0, t0 + 50 * ms);
  CHECK(w.stats().syncs == 1);
  w.tick(t0 + 90 * ms);
  CHECK(w.stats().syncs == 1);
  w.tick(t0 + 100 * ms);
  CHECK(w.stats().syncs == 2);
  CHECK(w.stats().synced_messages == 2);
  w.tick(t0 + 300 * ms);         // nothing new: nothing to sync
  CHECK(w.stats().syncs == 2);
}

TEST_CASE("a new writer on a folder continues after its highest segment and overwrites nothing") {
  test::ScratchDir dir("continue");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  std::uint64_t first_id = 0;
  for (int run = 0; run < 3; ++run) {
    Writer w(cfg, {test::block_stream()});
    const auto b = block(static_cast<std::uint64_t>(run));
    w.append(0, &b, sizeof b, 0, 0);
    if (run == 0) first_id = w.recording_id();
    else CHECK(w.recording_id() != first_id);
  }
  const auto files = list_segments(dir.path);
  REQUIRE(files.size() == 3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    const Segment seg = read_segment(files[i].path);
    CHECK(seg.scan.clean());
    REQUIRE(seg.scan.messages.size() == 1);
    msg::SampleBlock b;
    REQUIRE(decode(seg, seg.scan.messages[0], b));
    CHECK(b.hdr.seq == i);
  }
  CHECK(resolve_segments(dir.path).size() == 3);
}

TEST_CASE("append allocates nothing, index records and fsync included") {
  test::ScratchDir dir("alloc");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("every:5");
  cfg.index_every = 4;
  Writer w(cfg, {test::block_stream()});
  const auto b = block(1);
  w.append(0, &b, sizeof b, 0, 0);
  const long before = model_test_allocations();
  for (std::uint64_t k = 1; k < 50; ++k) w.append(0, &b, sizeof b, 0, 0);
  const long during = model_test_allocations() - before;
  CHECK(during == 0);
}

TEST_CASE("a write the file system refuses throws, leaves the segment whole to its last record, and recording goes on after") {
  test::ScratchDir dir("full");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  Writer w(cfg, {test::block_stream()});
  // A file size limit stands in for a full disk: write(2) then fails (EFBIG) part-way through a record.
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  const auto old_handler = signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 50'000;
  REQUIRE(setrlimit(RLIMIT_FSIZE, &small) == 0);
  std::uint64_t written = 0, refused = 0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const auto b = block(k);
    try {
      w.append(0, &b, sizeof b, 0, 0);
      ++written;
    } catch (const Error& e) {
      ++refused;
      CHECK(e.code() == Exit::unavailable);
      CHECK(std::string(e.what()).find(w.path()) != std::string::npos);
    }
  }
  setrlimit(RLIMIT_FSIZE, &old);
  signal(SIGXFSZ, old_handler);
  CHECK(written == 11);  // 11 records of 4.4 KiB fit in 50 000 bytes with the header
  CHECK(refused == 9);
  CHECK(w.stats().write_errors == 9);
  const auto b = block(99);
  w.append(0, &b, sizeof b, 0, 0);  // room again: it goes on
  w.close();
  const Segment seg = read_segment(w.path());
  CHECK(seg.scan.clean());
  REQUIRE(seg.scan.messages.size() == 12);
  CHECK(seg.scan.messages.back().seq == 99);
}

TEST_CASE("bad configurations are refused with what to change") {
  test::ScratchDir dir("bad");
  WriterConfig cfg;
  cfg.dir = dir.path;
  CHECK_THROWS_AS(Writer(cfg, {}), Error);
  cfg.name = "a/b";
  CHECK_THROWS_AS(Writer(cfg, {test::block_stream()}), Error);
  cfg.name = "rec";
  CHECK_THROWS_AS(Writer(cfg, {{"a-topic-name-that-is-much-too-long-for-it", "SampleBlock", 10, 2}}), Error);
  cfg.index_every = 0;
  CHECK_THROWS_AS(Writer(cfg, {test::block_stream()}), Error);
  cfg.index_every = 16;
  cfg.dir = "/proc/myoflow-cannot-be-here";
  CHECK_THROWS_AS(Writer(cfg, {test::block_stream()}), Error);
}

}  // TEST_SUITE
