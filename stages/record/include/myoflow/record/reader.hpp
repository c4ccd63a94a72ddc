#pragma once
// Reader: checks one recording segment completely and says what it holds.
//
//   auto seg = record::read_segment("rec/rec-000000.myorec");      // the file's bytes + scan_segment()
//   if (seg.scan.torn) log::warn("{}", seg.scan.torn->text());    // a crash cut the tail: reported, not misread
//   for (const auto& m : seg.scan.messages) {
//     msg::SampleBlock b;
//     if (seg.stream(m).type == "SampleBlock" && record::decode(seg, m, b)) use(b);
//   }
//
// scan_segment() is a plain function over a byte buffer: it never throws on any input and never
// reads outside it (the fuzzing entry point). It walks the records from the preamble on and
// checks each head CRC, payload CRC, length and number; the header first, the index records
// against the messages they list, the trailer against the whole segment.
//
// When a record is not whole (cut short, bad magic, a CRC that fails), the scan looks for the
// next whole record further on (at 8-byte steps):
//   - none: the bytes from the bad record to the end are a torn tail, what an interrupted
//     append leaves after a crash or power cut. It is reported (`torn`, file and offset) and
//     ignored; every record before it stands. Only a segment without a trailer can have one.
//   - some: the segment is damaged in the middle: `damage` lists each skipped byte range with
//     its reason; the records after it are still read (each is whole by its own CRCs).
// A segment is `clean` when its header is good, there is no damage, no torn tail and no index
// problem, and a trailer ends it.

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "myoflow/record/format.hpp"
#include "myoflow/record/sample_pack.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::record {

struct Problem {
  std::string file;
  std::uint64_t offset = 0;  // byte offset in the file
  std::uint64_t bytes = 0;   // bytes affected (skipped or cut)
  std::string what;
  std::string text() const;  // "<file>: byte <offset>: <what>"
};

struct Stream {
  std::string topic;
  std::string type;
  std::uint32_t type_bytes = 0;
  std::uint32_t schema_version = 0;
};

struct SegmentHeader {
  std::uint32_t format_version = 0;
  std::uint64_t recording_id = 0;
  std::uint32_t segment = 0;
  std::uint64_t first_message = 0;
  std::int64_t created_unix_ns = 0;
  std::vector<Stream> streams;
  std::string text;  // the description: graph, node, parameters
};

/// One whole message record: its payload is bytes [offset + head_bytes, + payload_bytes).
struct MessageRef {
  std::uint64_t offset = 0;
  std::uint64_t number = 0;  // record number in the segment
  std::int64_t t_ns = 0;
  std::uint32_t stream = 0;
  std::uint32_t payload_bytes = 0;
  std::uint64_t seq = 0;     // Header.seq of the message (0 if the payload is too short to hold one)
  std::uint16_t flags = 0;   // the record head's: flag_packed_rows
};

struct Trailer {
  CloseReason reason = CloseReason::close;
  std::uint64_t n_messages = 0;
  std::vector<StreamCount> streams;
};

struct Scan {
  std::string file;
  std::uint64_t file_bytes = 0;
  bool header_ok = false;
  SegmentHeader header;
  std::vector<MessageRef> messages;        // every whole message record, in file order
  std::uint64_t index_records = 0;
  std::uint64_t indexed_messages = 0;      // messages listed by index records that agree with the scan
  std::optional<Trailer> trailer;
  std::uint64_t valid_bytes = 0;           // end of the last whole record
  std::optional<Problem> torn;             // the torn tail, if any
  std::vector<Problem> damage;             // skipped ranges in the middle; a bad header is here too
  std::vector<Problem> index_problems;     // index or trailer that contradict the records
  bool clean() const noexcept { return header_ok && !torn && damage.empty() && index_problems.empty() && trailer; }
};

/// Checks the bytes of one segment; `file` names it in problems. Never throws (but bad_alloc).
Scan scan_segment(std::span<const std::uint8_t> bytes, const std::string& file);

/// A segment read into memory with its scan.
struct Segment {
  std::vector<std::uint8_t> bytes;
  Scan scan;
  const Stream& stream(const MessageRef& m) const { return scan.header.streams.at(m.stream); }
  std::span<const std::uint8_t> payload(const MessageRef& m) const {
    return {bytes.data() + m.offset + head_bytes, m.payload_bytes};
  }
};
/// Reads and scans a segment file. Throws Error(Exit::data) if it cannot be read.
Segment read_segment(const std::string& path);

/// Copies message m into out, zero-filling what the record did not store. False (and out
/// untouched) unless m's stream is of type T, at this schema version and size.
template <msg::Topic T> bool decode(const Segment& seg, const MessageRef& m, T& out) noexcept {
  const Stream& s = seg.scan.header.streams[m.stream];
  if (s.type != msg::TypeTraits<T>::name || s.type_bytes != sizeof(T) || s.schema_version != msg::schema_version ||
      m.payload_bytes > sizeof(T))
    return false;
  if ((m.flags & flag_packed_rows) != 0) {
    if constexpr (std::is_same_v<T, msg::SampleBlock>) return unpack_sample_block(seg.payload(m), out);
    return false;
  }
  auto* p = reinterpret_cast<unsigned char*>(&out);
  std::memcpy(p, seg.bytes.data() + m.offset + head_bytes, m.payload_bytes);
  std::memset(p + m.payload_bytes, 0, sizeof(T) - m.payload_bytes);
  return true;
}

/// Why a stream cannot be decoded as T ("" if it can): type, size or schema version differ.
std::string decode_problem(const Stream& s, std::string_view type, std::uint32_t type_bytes);

}  // namespace myoflow::record
