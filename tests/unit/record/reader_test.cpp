// The recording reader: a torn tail (a cut at any byte of the last record, or a last record
// that a power cut left as zeros) is reported with its offset and every record before it is
// intact; a damaged record in the middle is reported and skipped, never misread; an index that
// contradicts the records is reported; no input whatever makes it throw or read out of bounds.

#include "myoflow/record/reader.hpp"

#include <doctest/doctest.h>

#include <random>

#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/crc32.hpp"
#include "record_fixture.hpp"

using namespace myoflow;
using namespace myoflow::record;
using test::block;

namespace {

// A crashed writer's segment: n blocks, no index record yet, no trailer (the bytes up to the
// end of the last message of a closed segment are exactly that).
std::vector<std::uint8_t> crashed_segment(const std::string& dir, std::uint64_t n) {
  WriterConfig cfg;
  cfg.dir = dir;
  cfg.fsync = parse_fsync("none");
  cfg.index_every = 65536;
  {
    Writer w(cfg, {test::block_stream()});
    for (std::uint64_t k = 0; k < n; ++k) {
      const auto b = block(k);
      w.append(0, &b, sizeof b, static_cast<std::int64_t>(k), 0);
    }
  }
  auto bytes = test::file_bytes(list_segments(dir).at(0).path);
  const Scan s = scan_segment(bytes, "x");
  REQUIRE(s.clean());
  bytes.resize(s.messages.back().offset + record_bytes(s.messages.back().payload_bytes));
  return bytes;
}

void check_blocks(const std::vector<std::uint8_t>& bytes, const Scan& s, std::uint64_t n) {
  Segment seg{bytes, s};
  REQUIRE(s.messages.size() == n);
  for (std::uint64_t k = 0; k < n; ++k) {
    msg::SampleBlock b;
    REQUIRE(decode(seg, s.messages[k], b));
    const auto want = block(k);
    CHECK(std::memcmp(&b, &want, sizeof b) == 0);
  }
}

// Rewrites the payload CRC of the record at offset (after an edit that must pass the CRCs).
void reseal(std::vector<std::uint8_t>& bytes, std::uint64_t offset) {
  RecordHead h;
  std::memcpy(&h, bytes.data() + offset, sizeof h);
  const std::size_t pad = padded(h.payload_bytes);
  const std::uint32_t crc = runtime::crc32_ieee(0, bytes.data() + offset + head_bytes, pad);
  std::memcpy(bytes.data() + offset + head_bytes + pad, &crc, 4);
}

}  // namespace

TEST_SUITE("record.reader") {

TEST_CASE("a cut at every byte of the last record is a torn tail at its offset, the records before it intact") {
  test::ScratchDir dir("torn");
  const std::uint64_t n = 5;
  const auto whole = crashed_segment(dir.path, n);
  const Scan full = scan_segment(whole, "seg");
  CHECK_FALSE(full.torn);
  CHECK_FALSE(full.trailer);
  CHECK_FALSE(full.clean());  // a crashed writer's segment: whole records, no trailer
  CHECK(full.damage.empty());
  check_blocks(whole, full, n);
  const std::uint64_t last = full.messages.back().offset;
  std::uint64_t torn = 0;
  for (std::uint64_t cut = last + 1; cut < whole.size(); ++cut) {
    const std::vector<std::uint8_t> bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut));
    const Scan s = scan_segment(bytes, "seg");
    REQUIRE(s.torn);
    CHECK(s.torn->offset == last);
    CHECK(s.torn->bytes == cut - last);
    CHECK(s.torn->file == "seg");
    CHECK(s.damage.empty());
    CHECK(s.index_problems.empty());
    CHECK(s.valid_bytes == last);
    CHECK(s.messages.size() == n - 1);
    ++torn;
  }
  CHECK(torn == record_bytes(sizeof(msg::SampleBlock)) - 1);
  check_blocks(whole, scan_segment(std::span(whole).first(last + 100), "seg"), n - 1);
  // A cut on a record boundary leaves nothing torn.
  const Scan at_boundary = scan_segment(std::span(whole).first(last), "seg");
  CHECK_FALSE(at_boundary.torn);
  CHECK(at_boundary.messages.size() == n - 1);
}

TEST_CASE("a last record of the right length that a power cut left as zeros is a torn tail") {
  test::ScratchDir dir("zeros");
  auto bytes = crashed_segment(dir.path, 4);
  const std::uint64_t last = scan_segment(bytes, "seg").messages.back().offset;
  SUBCASE("payload zeroed") { std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(last + head_bytes), bytes.end(), 0); }
  SUBCASE("whole record zeroed") { std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(last), bytes.end(), 0); }
  SUBCASE("zeros appended after a torn record") {
    bytes.resize(last + 100);
    bytes.resize(last + 20000, 0);
  }
  const Scan s = scan_segment(bytes, "seg");
  REQUIRE(s.torn);
  CHECK(s.torn->offset == last);
  CHECK(s.damage.empty());
  check_blocks(bytes, s, 3);
}

TEST_CASE("a flipped byte in a middle record is damage at its offset, the records on both sides read whole") {
  test::ScratchDir dir("flip");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  {
    Writer w(cfg, {test::block_stream()});
    for (std::uint64_t k = 0; k < 6; ++k) {
      const auto b = block(k);
      w.append(0, &b, sizeof b, static_cast<std::int64_t>(k), 0);
    }
  }
  const std::string path = list_segments(dir.path).at(0).path;
  const auto good = test::file_bytes(path);
  const Scan g = scan_segment(good, path);
  REQUIRE(g.clean());
  const std::uint64_t third = g.messages[2].offset;
  for (const std::uint64_t at : {third + 3, third + 37, third + head_bytes + 1000, third + record_bytes(sizeof(msg::SampleBlock)) - 6}) {
    auto bytes = good;
    bytes[at] ^= 0x10;
    const Scan s = scan_segment(bytes, path);
    CAPTURE(at - third);
    CHECK_FALSE(s.torn);
    REQUIRE(s.damage.size() == 1);
    CHECK(s.damage[0].offset == third);
    CHECK(s.damage[0].bytes == record_bytes(sizeof(msg::SampleBlock)));
    CHECK(s.damage[0].text().find(path + ": byte " + std::to_string(third)) == 0);
    REQUIRE(s.messages.size() == 5);
    Segment seg{bytes, s};
    for (std::size_t i = 0; i < 5; ++i) {
      msg::SampleBlock b;
      REQUIRE(decode(seg, s.messages[i], b));
      CHECK(b.hdr.seq == (i < 2 ? i : i + 1));
      const auto want = block(b.hdr.seq);
      CHECK(std::memcmp(&b, &want, sizeof b) == 0);
    }
    CHECK_FALSE(s.clean());
    CHECK_FALSE(s.index_problems.empty());  // the index and trailer list a message that is not there
  }
}

TEST_CASE("a damaged header is reported and no message is typed without it") {
  test::ScratchDir dir("header");
  auto bytes = crashed_segment(dir.path, 3);
  bytes[preamble_bytes + head_bytes + 2] ^= 1;  // inside the header's payload
  const Scan s = scan_segment(bytes, "seg");
  CHECK_FALSE(s.header_ok);
  REQUIRE_FALSE(s.damage.empty());
  CHECK(s.damage[0].offset == preamble_bytes);
  CHECK(s.messages.empty());
  bytes[0] = 'X';
  const Scan t = scan_segment(bytes, "seg");
  REQUIRE(t.damage.size() == 1);
  CHECK(t.damage[0].what.find("preamble") != std::string::npos);
}

TEST_CASE("an index entry that disagrees with its message is an index problem, the records still whole") {
  test::ScratchDir dir("index");
  WriterConfig cfg;
  cfg.dir = dir.path;
  cfg.fsync = parse_fsync("none");
  cfg.index_every = 4;
  {
    Writer w(cfg, {test::block_stream()});
    for (std::uint64_t k = 0; k < 10; ++k) {
      const auto b = block(k);
      w.append(0, &b, sizeof b, static_cast<std::int64_t>(k), 0);
    }
  }
  auto bytes = test::file_bytes(list_segments(dir.path).at(0).path);
  const Scan g = scan_segment(bytes, "seg");
  REQUIRE(g.clean());
  CHECK(g.index_records == 3);
  CHECK(g.indexed_messages == 10);
  // The first index record follows the 4th message; its 2nd entry's seq becomes 99.
  const std::uint64_t index_at = g.messages[3].offset + record_bytes(g.messages[3].payload_bytes);
  const std::uint64_t seq_at = index_at + head_bytes + sizeof(IndexFixed) + sizeof(IndexEntry) + offsetof(IndexEntry, seq);
  const std::uint64_t wrong = 99;
  std::memcpy(bytes.data() + seq_at, &wrong, 8);
  reseal(bytes, index_at);
  const Scan s = scan_segment(bytes, "seg");
  CHECK(s.damage.empty());
  CHECK_FALSE(s.torn);
  CHECK(s.messages.size() == 10);
  REQUIRE_FALSE(s.index_problems.empty());
  CHECK(s.index_problems[0].offset == index_at);
  CHECK(s.index_problems[0].what.find("entry 1") != std::string::npos);
  CHECK_FALSE(s.clean());
}

TEST_CASE("no input makes the scan throw: empty, short, random, and every truncation of a small segment") {
  test::ScratchDir dir("garbage");
  const auto whole = crashed_segment(dir.path, 2);
  CHECK_FALSE(scan_segment({}, "e").header_ok);
  CHECK(scan_segment({}, "e").torn);  // an empty file: a segment cut short as it was created
  for (std::size_t cut = 0; cut < whole.size(); cut += 7) CHECK_NOTHROW(scan_segment(std::span(whole).first(cut), "t"));
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 300; ++trial) {
    auto bytes = whole;
    for (int k = 0; k < 1 + trial % 9; ++k) bytes[rng() % bytes.size()] = static_cast<std::uint8_t>(rng());
    CHECK_NOTHROW(scan_segment(bytes, "r"));
    std::vector<std::uint8_t> noise(rng() % 5000);
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
    if (noise.size() >= preamble_bytes) std::memcpy(noise.data(), file_magic, preamble_bytes);
    CHECK_NOTHROW(scan_segment(noise, "n"));
  }
}

}  // TEST_SUITE
