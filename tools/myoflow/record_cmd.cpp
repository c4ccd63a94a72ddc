// `myoflow record info|export` (record_cmd.hpp).

#include "record_cmd.hpp"

#include <ctime>
#include <map>
#include <set>

#include <fmt/format.h>

#include "myoflow/record/export.hpp"
#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::tool {
namespace {

const char* reason(record::CloseReason r) {
  switch (r) {
    case record::CloseReason::close: return "closed";
    case record::CloseReason::rotate_size: return "rotated by size";
    case record::CloseReason::rotate_time: return "rotated by time";
  }
  return "closed (unknown reason)";
}

// What the recording says about one stream, over all its segments.
struct StreamSummary {
  std::string type;
  std::uint64_t messages = 0, holes = 0, backwards = 0, first_seq = 0, last_seq = 0;
  std::int64_t first_t = 0, last_t = 0;
  bool end_of_stream = false;
  std::set<std::uint32_t> sessions, recordings, stream_ids, channels;
  std::set<double> rates;
  std::uint64_t samples = 0;
  std::uint64_t input_gaps = 0, input_dropped = 0;  // from the last trailer
};

void observe(StreamSummary& s, const record::Segment& seg, const record::MessageRef& m) {
  const auto p = seg.payload(m);
  msg::Header h{};
  std::memcpy(&h, p.data(), std::min(p.size(), sizeof h));
  if (s.messages == 0) {
    s.first_seq = h.seq;
    s.first_t = m.t_ns;
  } else if (h.seq > s.last_seq) {
    s.holes += h.seq - s.last_seq - 1;
  } else {
    ++s.backwards;
  }
  s.last_seq = h.seq;
  s.last_t = m.t_ns;
  ++s.messages;
  s.sessions.insert(h.session_id);
  s.recordings.insert(h.recording_id);
  s.stream_ids.insert(h.stream_id);
  s.end_of_stream = msg::is_end_of_stream(h);
  msg::SampleBlock b;
  if (s.type == "SampleBlock" && record::decode(seg, m, b)) {
    s.channels.insert(b.n_channels);
    s.rates.insert(b.sample_rate_hz);
    s.samples += b.n_samples;
  }
}

template <class C> std::string list(const C& c, std::size_t most = 6) {
  std::string out;
  std::size_t n = 0;
  for (const auto& v : c) {
    if (n++ == most) return out + fmt::format(", ... ({} in all)", c.size());
    out += fmt::format("{}{}", out.empty() ? "" : ", ", v);
  }
  return out;
}

}  // namespace

int run_record_info(const RecordInfoOptions& o) {
  const auto files = record::resolve_segments(o.path);
  fmt::print("recording {}: {} segment(s)\n", o.path, files.size());
  std::map<std::string, StreamSummary> streams;  // by topic
  std::vector<std::string> order;
  std::uint64_t torn = 0, bad = 0;
  std::string description;
  for (const auto& f : files) {
    const record::Segment seg = record::read_segment(f);
    const record::Scan& s = seg.scan;
    fmt::print("\n{}: {} bytes\n", f, s.file_bytes);
    if (s.header_ok) {
      const auto& h = s.header;
      fmt::print("  segment {} of recording {:016x}, created {}, format {}, {} earlier message(s)\n", h.segment,
                 h.recording_id, runtime::utc_iso8601(h.created_unix_ns), h.format_version, h.first_message);
      for (std::size_t i = 0; i < h.streams.size(); ++i)
        fmt::print("  stream {}: {} ({}, {} bytes, schema version {})\n", i, h.streams[i].topic, h.streams[i].type,
                   h.streams[i].type_bytes, h.streams[i].schema_version);
      if (description.empty()) description = h.text;
    } else {
      fmt::print("  no usable header\n");
    }
    std::vector<std::uint64_t> per(s.header.streams.size(), 0);
    for (const auto& m : s.messages) {
      ++per[m.stream];
      const auto& st = s.header.streams[m.stream];
      auto [it, fresh] = streams.try_emplace(st.topic);
      if (fresh) {
        it->second.type = st.type;
        order.push_back(st.topic);
      }
      observe(it->second, seg, m);
    }
    std::string counts;
    for (std::size_t i = 0; i < per.size(); ++i)
      counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", s.header.streams[i].topic, per[i]);
    fmt::print("  {} message(s) ({}), {} index record(s) listing {}\n", s.messages.size(), counts, s.index_records,
               s.indexed_messages);
    if (s.trailer) {
      fmt::print("  {} cleanly\n", reason(s.trailer->reason));
      for (std::size_t i = 0; i < s.trailer->streams.size() && i < s.header.streams.size(); ++i) {
        auto& sum = streams[s.header.streams[i].topic];
        sum.input_gaps = s.trailer->streams[i].input_gaps;
        sum.input_dropped = s.trailer->streams[i].input_dropped;
      }
    } else {
      fmt::print("  no trailer: the writer crashed, was killed or is still writing; {} byte(s) whole\n", s.valid_bytes);
    }
    if (s.torn) {
      ++torn;
      fmt::print("  TORN TAIL: {}\n", s.torn->text());
    }
    for (const auto& d : s.damage) fmt::print("  DAMAGED: {}\n", d.text());
    for (const auto& p : s.index_problems) fmt::print("  INDEX: {}\n", p.text());
    bad += s.damage.size() + s.index_problems.size() + (s.header_ok ? 0 : 1);
  }
  fmt::print("\nstreams over the recording:\n");
  for (const auto& topic : order) {
    const auto& s = streams.at(topic);
    fmt::print("  {} ({}): {} messages, seq {}..{}, {} missing by seq{}, {:.1f} s recorded, sessions {}, recordings {}, "
               "stream_id {}{}\n", topic, s.type, s.messages, s.first_seq, s.last_seq, s.holes,
               s.backwards > 0 ? fmt::format(" ({} restarts or repeats)", s.backwards) : std::string(),
               static_cast<double>(s.last_t - s.first_t) / 1e9, list(s.sessions), list(s.recordings), list(s.stream_ids),
               s.end_of_stream ? ", ends with end of stream" : "");
    if (s.type == "SampleBlock")
      fmt::print("    {} samples, channels {}, rate {} Hz\n", s.samples, list(s.channels), list(s.rates));
    fmt::print("    recorder input: {} gaps, {} not written (last trailer)\n", s.input_gaps, s.input_dropped);
  }
  if (!description.empty()) {
    fmt::print("\ndescription:\n");
    std::size_t start = 0;
    while (start < description.size()) {
      const auto end = std::min(description.find('\n', start), description.size());
      fmt::print("  {}\n", description.substr(start, end - start));
      start = end + 1;
    }
  }
  if (bad > 0) {
    fmt::print("\nDAMAGED: {} problem(s) above; whole records still read (rec:?damaged=skip)\n", bad);
    return static_cast<int>(Exit::data);
  }
  fmt::print("\n{}\n", torn > 0 ? fmt::format("every record whole; {} torn tail(s): what a crash leaves, the data before "
                                              "each is intact", torn)
                                : std::string("every record whole, no torn tail"));
  return 0;
}

int run_record_export(const RecordExportOptions& o) {
  const auto r = record::export_recording(o.path, o.out, record::parse_export_format(o.format), o.topics);
  for (const auto& p : r.problems) fmt::print(stderr, "warning: {}\n", p.text());
  fmt::print("exported {} messages to {} ({} files)\n", r.messages, o.out, r.files.size());
  return 0;
}

}  // namespace myoflow::tool
