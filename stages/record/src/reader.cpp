// The segment reader (reader.hpp): one pass over the bytes, every record checked by its CRCs,
// the index and trailer checked against what the pass found.

#include "myoflow/record/reader.hpp"

#include <fstream>

#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::record {
namespace {

template <class T> T load(const std::uint8_t* p) noexcept {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::string name_of(const char* field, std::size_t n, bool& ok) {
  const void* nul = std::memchr(field, '\0', n);
  if (nul == nullptr) {
    ok = false;
    return {};
  }
  return std::string(field, static_cast<const char*>(nul));
}

class Scanner {
 public:
  Scanner(std::span<const std::uint8_t> b, const std::string& file) : b_(b) {
    s_.file = file;
    s_.file_bytes = b.size();
  }

  Scan run() {
    const std::size_t n = b_.size();
    if (n < preamble_bytes || std::memcmp(b_.data(), file_magic, preamble_bytes) != 0) {
      // An empty segment is cut short as created too (and memcmp must not see its null data()).
      if (n == 0 || std::memcmp(b_.data(), file_magic, std::min(n, preamble_bytes)) == 0)
        s_.torn = problem(0, n, fmt::format("the segment ends inside its preamble ({} of {} bytes): cut short as it "
                                            "was created", n, preamble_bytes));
      else
        s_.damage.push_back(problem(0, n, "no MYOFREC1 preamble: not a myoflow recording segment"));
      return std::move(s_);
    }
    std::size_t pos = preamble_bytes;
    s_.valid_bytes = pos;
    while (pos < n) {
      RecordHead h{};
      std::string why = whole_at(pos, h);
      if (why.empty()) {
        take(h, pos);
        pos += record_bytes(h.payload_bytes);
        s_.valid_bytes = pos;
        skipped_ = false;
        continue;
      }
      std::size_t q = pos + 8;
      RecordHead next{};
      while (q + head_bytes + tail_bytes <= n && !whole_at(q, next).empty()) q += 8;
      if (q + head_bytes + tail_bytes > n) {
        s_.torn = problem(pos, n - pos, fmt::format("torn tail: {}; the last {} bytes are not a whole record and are "
                                                    "ignored", why, n - pos));
        break;
      }
      s_.damage.push_back(problem(pos, q - pos, fmt::format("{}; {} bytes skipped to the next whole record", why, q - pos)));
      skipped_ = true;
      pos = q;
    }
    if (s_.trailer && s_.torn) {  // a closed segment cannot have been torn: bytes after it are damage
      s_.torn->what = "bytes after the trailer: " + s_.torn->what;
      s_.damage.push_back(*s_.torn);
      s_.torn.reset();
    }
    if (!saw_header_ && s_.damage.empty() && !s_.torn)
      s_.damage.push_back(problem(preamble_bytes, 0, "the segment has no header record"));
    return std::move(s_);
  }

 private:
  Problem problem(std::uint64_t offset, std::uint64_t bytes, std::string what) const {
    return Problem{s_.file, offset, bytes, std::move(what)};
  }

  // "" if a whole record starts at pos (h filled), else why not.
  std::string whole_at(std::size_t pos, RecordHead& h) const {
    const std::size_t left = b_.size() - pos;
    if (left < head_bytes) return fmt::format("a record head cut short ({} of {} bytes)", left, head_bytes);
    std::memcpy(&h, b_.data() + pos, sizeof h);
    if (h.magic != record_magic) return "no record magic where a record should start";
    if (runtime::crc32_ieee(0, &h, offsetof(RecordHead, head_crc)) != h.head_crc) return "the record head fails its CRC";
    if (h.payload_bytes > max_payload_bytes)
      return fmt::format("a payload length of {} bytes, beyond the limit of {}", h.payload_bytes, max_payload_bytes);
    if (h.kind < 1 || h.kind > 4) return fmt::format("unknown record kind {}", h.kind);
    const std::size_t total = record_bytes(h.payload_bytes);
    if (left < total) return fmt::format("a {}-byte record cut short ({} bytes there)", total, left);
    const auto t = load<RecordTail>(b_.data() + pos + total - tail_bytes);
    if (t.record_bytes != total) return "the record tail's length disagrees with its head";
    if (runtime::crc32_ieee(0, b_.data() + pos + head_bytes, padded(h.payload_bytes)) != t.crc)
      return "the record payload fails its CRC";
    return {};
  }

  void take(const RecordHead& h, std::size_t pos) {
    if (h.number != records_ && !skipped_)
      s_.index_problems.push_back(problem(pos, 0, fmt::format("record number {} where {} was expected", h.number, records_)));
    records_ = h.number + 1;
    const std::uint8_t* p = b_.data() + pos + head_bytes;
    if (s_.trailer) s_.index_problems.push_back(problem(pos, 0, "a record after the trailer"));
    switch (static_cast<Kind>(h.kind)) {
      case Kind::header: return take_header(h, pos, p);
      case Kind::message: return take_message(h, pos, p);
      case Kind::index: return take_index(h, pos, p);
      case Kind::trailer: return take_trailer(h, pos, p);
    }
  }

  void take_header(const RecordHead& h, std::size_t pos, const std::uint8_t* p) {
    if (saw_header_ || pos != preamble_bytes) {
      s_.index_problems.push_back(problem(pos, 0, "a header record where a header cannot be"));
      return;
    }
    saw_header_ = true;
    auto bad = [&](std::string why) { s_.damage.push_back(problem(pos, record_bytes(h.payload_bytes), "header: " + why)); };
    if (h.payload_bytes < sizeof(HeaderFixed)) return bad("shorter than its fixed part");
    const auto f = load<HeaderFixed>(p);
    if (f.format_version != format_version)
      return bad(fmt::format("format version {}; this reader reads version {}", f.format_version, format_version));
    if (f.n_streams < 1 || f.n_streams > max_streams) return bad(fmt::format("{} streams (1..{})", f.n_streams, max_streams));
    if (h.payload_bytes != sizeof(HeaderFixed) + std::uint64_t{f.n_streams} * sizeof(StreamDesc) + f.text_bytes)
      return bad("its length disagrees with its stream count and text length");
    SegmentHeader out;
    out.format_version = f.format_version;
    out.recording_id = f.recording_id;
    out.segment = f.segment;
    out.first_message = f.first_message;
    out.created_unix_ns = f.created_unix_ns;
    for (std::uint32_t i = 0; i < f.n_streams; ++i) {
      const auto d = load<StreamDesc>(p + sizeof(HeaderFixed) + i * sizeof(StreamDesc));
      bool ok = true;
      Stream s{name_of(d.topic, name_bytes, ok), name_of(d.type, name_bytes, ok), d.type_bytes, d.schema_version};
      if (!ok || s.topic.empty() || s.type.empty()) return bad(fmt::format("stream {} has a malformed name", i));
      if (s.type_bytes == 0 || s.type_bytes > max_payload_bytes) return bad(fmt::format("stream {} has a type size of {}", i, s.type_bytes));
      out.streams.push_back(std::move(s));
    }
    const auto* text = reinterpret_cast<const char*>(p + sizeof(HeaderFixed) + f.n_streams * sizeof(StreamDesc));
    out.text.assign(text, f.text_bytes);
    s_.header = std::move(out);
    s_.header_ok = true;
  }

  void take_message(const RecordHead& h, std::size_t pos, const std::uint8_t* p) {
    if (!s_.header_ok) {  // reported once: the header's damage says why
      if (untyped_++ == 0) s_.index_problems.push_back(problem(pos, 0, "messages without a good header: their streams are unknown"));
      return;
    }
    if (h.stream >= s_.header.streams.size() || h.payload_bytes > s_.header.streams[h.stream].type_bytes) {
      s_.index_problems.push_back(problem(pos, 0, fmt::format("a message of stream {} ({} bytes) that the stream table "
                                                              "does not allow", h.stream, h.payload_bytes)));
      return;
    }
    const Stream& st = s_.header.streams[h.stream];
    if ((h.flags & ~flag_packed_rows) != 0 || ((h.flags & flag_packed_rows) != 0 && st.type != "SampleBlock")) {
      s_.index_problems.push_back(problem(pos, 0, fmt::format("a {} message with flags {:#x}, which this reader does not "
                                                              "know", st.type, h.flags)));
      return;
    }
    MessageRef m{pos, h.number, h.t_ns, h.stream, h.payload_bytes, 0, h.flags};
    if (h.payload_bytes >= offsetof(msg::Header, seq) + sizeof(std::uint64_t))
      m.seq = load<std::uint64_t>(p + offsetof(msg::Header, seq));
    s_.messages.push_back(m);
  }

  void take_index(const RecordHead& h, std::size_t pos, const std::uint8_t* p) {
    ++s_.index_records;
    auto bad = [&](std::string why) { s_.index_problems.push_back(problem(pos, 0, "index: " + why)); };
    const std::uint64_t prev = last_index_;
    last_index_ = pos;
    if (h.payload_bytes < sizeof(IndexFixed)) return bad("shorter than its fixed part");
    const auto f = load<IndexFixed>(p);
    if (h.payload_bytes != sizeof(IndexFixed) + std::uint64_t{f.n_entries} * sizeof(IndexEntry))
      return bad("its length disagrees with its entry count");
    if (f.prev_index != prev) return bad(fmt::format("it points back to byte {}, the previous index is at {}", f.prev_index, prev));
    if (f.first_message != listed_ || listed_ + f.n_entries != s_.messages.size())
      return bad(fmt::format("it lists messages {}..{} of the segment; the records since the previous index are {}..{}",
                             f.first_message, f.first_message + f.n_entries, listed_, s_.messages.size()));
    for (std::uint32_t i = 0; i < f.n_entries; ++i) {
      const auto e = load<IndexEntry>(p + sizeof(IndexFixed) + i * sizeof(IndexEntry));
      const MessageRef& m = s_.messages[listed_ + i];
      if (e.offset != m.offset || e.seq != m.seq || e.t_ns != m.t_ns || e.stream != m.stream ||
          e.payload_bytes != m.payload_bytes)
        return bad(fmt::format("entry {} (byte {}) disagrees with the message record at byte {}", i, e.offset, m.offset));
    }
    listed_ += f.n_entries;
    s_.indexed_messages = listed_;
  }

  void take_trailer(const RecordHead& h, std::size_t pos, const std::uint8_t* p) {
    auto bad = [&](std::string why) { s_.index_problems.push_back(problem(pos, 0, "trailer: " + why)); };
    Trailer t;
    if (h.payload_bytes < sizeof(TrailerFixed)) return bad("shorter than its fixed part");
    const auto f = load<TrailerFixed>(p);
    if (h.payload_bytes != sizeof(TrailerFixed) + std::uint64_t{f.n_streams} * sizeof(StreamCount))
      return bad("its length disagrees with its stream count");
    t.reason = static_cast<CloseReason>(f.reason);
    t.n_messages = f.n_messages;
    for (std::uint32_t i = 0; i < f.n_streams; ++i)
      t.streams.push_back(load<StreamCount>(p + sizeof(TrailerFixed) + i * sizeof(StreamCount)));
    s_.trailer = t;
    if (f.last_index != last_index_) bad(fmt::format("the last index is at byte {}, not {}", last_index_, f.last_index));
    if (f.n_messages != s_.messages.size() || listed_ != s_.messages.size())
      bad(fmt::format("{} messages counted, {} found, {} indexed", f.n_messages, s_.messages.size(), listed_));
    if (s_.header_ok) {
      if (f.n_streams != s_.header.streams.size()) return bad("its stream count differs from the header's");
      std::vector<std::uint64_t> per(f.n_streams, 0);
      for (const auto& m : s_.messages) ++per[m.stream];
      for (std::uint32_t i = 0; i < f.n_streams; ++i)
        if (per[i] != t.streams[i].messages)
          bad(fmt::format("stream {} counts {} messages, {} found", i, t.streams[i].messages, per[i]));
    }
  }

  std::span<const std::uint8_t> b_;
  Scan s_;
  bool saw_header_ = false;
  bool skipped_ = false;          // damage skipped since the last whole record
  std::uint64_t records_ = 0;     // the record number expected next
  std::uint64_t last_index_ = no_offset;
  std::uint64_t listed_ = 0;      // messages listed by index records so far
  std::uint64_t untyped_ = 0;     // messages passed over for want of a header
};

}  // namespace

std::string Problem::text() const { return fmt::format("{}: byte {}: {}", file, offset, what); }

Scan scan_segment(std::span<const std::uint8_t> bytes, const std::string& file) { return Scanner(bytes, file).run(); }

Segment read_segment(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(Exit::data, "recording segment {}: cannot open it: {}", path, std::strerror(errno));
  Segment s;
  s.bytes.resize(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(s.bytes.data()), static_cast<std::streamsize>(s.bytes.size())))
    throw Error(Exit::data, "recording segment {}: reading its {} bytes failed", path, s.bytes.size());
  s.scan = scan_segment(s.bytes, path);
  return s;
}

std::string decode_problem(const Stream& s, std::string_view type, std::uint32_t type_bytes) {
  if (s.type != type) return fmt::format("stream '{}' holds {}, not {}", s.topic, s.type, type);
  if (s.schema_version != msg::schema_version)
    return fmt::format("stream '{}' was recorded at schema version {}; this build reads version {}", s.topic,
                       s.schema_version, msg::schema_version);
  if (s.type_bytes != type_bytes)
    return fmt::format("stream '{}': {} was {} bytes when recorded, {} in this build", s.topic, s.type, s.type_bytes, type_bytes);
  return {};
}

}  // namespace myoflow::record
