#include "myoflow/sink/trace_records.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>

#include <fmt/format.h>

#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::sink {

TraceRecord make_record(const msg::Header& h, std::int64_t t_arrival_ns, bool payload) noexcept {
  TraceRecord r;
  r.seq = h.seq;
  r.stream_id = h.stream_id;
  r.session_id = h.session_id;
  r.recording_id = h.recording_id;
  r.label = h.label;
  r.flags = h.flags;
  r.payload = payload;
  r.source_time_ns = h.source_time_ns;
  r.t_arrival_ns = t_arrival_ns;
  r.n_trace = std::min(h.n_trace, msg::max_trace);
  for (std::uint32_t i = 0; i < r.n_trace; ++i) r.trace[i] = {h.trace[i].stage_id, h.trace[i].t_in_ns, h.trace[i].t_out_ns};
  return r;
}

const char* records_csv_header() noexcept {
  static_assert(msg::max_trace == 8, "the header below names 8 trace entries");
  return "seq,stream_id,session_id,recording_id,label,flags,payload,source_time_ns,t_arrival_ns,n_trace,"
         "stage_0,t_in_0,t_out_0,stage_1,t_in_1,t_out_1,stage_2,t_in_2,t_out_2,stage_3,t_in_3,t_out_3,"
         "stage_4,t_in_4,t_out_4,stage_5,t_in_5,t_out_5,stage_6,t_in_6,t_out_6,stage_7,t_in_7,t_out_7\n";
}

std::size_t format_record(const TraceRecord& r, char* buf, std::size_t capacity) noexcept {
  if (capacity < max_record_chars) return 0;
  char* out = fmt::format_to_n(buf, capacity, "{},{},{},{},{},{},{},{},{},{}", r.seq, r.stream_id, r.session_id,
                               r.recording_id, r.label, r.flags, r.payload ? 1 : 0, r.source_time_ns, r.t_arrival_ns,
                               r.n_trace)
                  .out;
  for (std::uint32_t i = 0; i < msg::max_trace; ++i) {
    const TraceRecord::Entry e = i < r.n_trace ? r.trace[i] : TraceRecord::Entry{};
    out = fmt::format_to_n(out, capacity - static_cast<std::size_t>(out - buf), ",{},{},{}", e.stage_id, e.t_in_ns,
                           e.t_out_ns)
              .out;
  }
  *out++ = '\n';
  return static_cast<std::size_t>(out - buf);
}

namespace {

constexpr std::size_t record_fields = 10 + 3 * msg::max_trace;

template <class T> T field(const std::string& text, std::size_t index, const char* name) {
  T v{};
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc{} || p != end)
    throw Error(Exit::data, "field {} ({}) is '{}', not a number of its type", index + 1, name, text);
  return v;
}

}  // namespace

TraceRecord parse_record(const std::string& line) {
  const std::vector<std::string> f = runtime::csv_fields(line);
  if (f.size() != record_fields)
    throw Error(Exit::data, "{} fields where a trace record has {}", f.size(), record_fields);
  TraceRecord r;
  r.seq = field<std::uint64_t>(f[0], 0, "seq");
  r.stream_id = field<std::uint32_t>(f[1], 1, "stream_id");
  r.session_id = field<std::uint32_t>(f[2], 2, "session_id");
  r.recording_id = field<std::uint32_t>(f[3], 3, "recording_id");
  r.label = field<std::int32_t>(f[4], 4, "label");
  r.flags = field<std::uint32_t>(f[5], 5, "flags");
  const auto payload = field<int>(f[6], 6, "payload");
  if (payload != 0 && payload != 1) throw Error(Exit::data, "field 7 (payload) is {}, not 0 or 1", payload);
  r.payload = payload == 1;
  r.source_time_ns = field<std::int64_t>(f[7], 7, "source_time_ns");
  r.t_arrival_ns = field<std::int64_t>(f[8], 8, "t_arrival_ns");
  r.n_trace = field<std::uint32_t>(f[9], 9, "n_trace");
  if (r.n_trace > msg::max_trace)
    throw Error(Exit::data, "field 10 (n_trace) is {}; a trace holds at most {} entries", r.n_trace, msg::max_trace);
  for (std::uint32_t i = 0; i < msg::max_trace; ++i) {
    const std::size_t k = 10 + 3 * i;
    TraceRecord::Entry e{field<std::uint16_t>(f[k], k, "stage"), field<std::int64_t>(f[k + 1], k + 1, "t_in"),
                         field<std::int64_t>(f[k + 2], k + 2, "t_out")};
    if (i < r.n_trace) r.trace[i] = e;
  }
  return r;
}

std::vector<TraceRecord> read_records_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(Exit::data, "cannot read trace records {}", path);
  std::vector<TraceRecord> out;
  std::string line;
  std::size_t n = 0;
  const std::string header(records_csv_header(), std::char_traits<char>::length(records_csv_header()) - 1);
  while (std::getline(in, line)) {
    ++n;
    if (n == 1) {
      if (line != header) throw Error(Exit::data, "{}:1: not a trace records file (its header differs from the sink's)", path);
      continue;
    }
    if (line.empty()) continue;
    try {
      out.push_back(parse_record(line));
    } catch (const Error& e) {
      throw Error(Exit::data, "{}:{}: {}", path, n, e.what());
    }
  }
  if (n == 0) throw Error(Exit::data, "{} is empty: not even the header of trace records", path);
  return out;
}

std::int64_t Breakdown::residual_ns() const noexcept {
  std::int64_t sum = 0;
  for (std::uint32_t i = 0; i < n; ++i) sum += compute_ns[i] + hop_ns[i];
  return end_to_end_ns - sum;
}

Breakdown breakdown(const TraceRecord& r) noexcept {
  Breakdown b;
  b.n = std::min(r.n_trace, msg::max_trace);
  b.complete = b.n > 0;
  for (std::uint32_t i = 0; i < b.n; ++i) {
    const auto& e = r.trace[i];
    if (e.t_out_ns == 0) {
      b.complete = false;
      continue;  // not stamped: neither its compute nor its hop is known
    }
    b.compute_ns[i] = e.t_out_ns - e.t_in_ns;
    b.hop_ns[i] = (i + 1 < b.n ? r.trace[i + 1].t_in_ns : r.t_arrival_ns) - e.t_out_ns;
  }
  b.end_to_end_ns = b.n > 0 ? r.t_arrival_ns - r.trace[0].t_in_ns : 0;
  return b;
}

}  // namespace myoflow::sink
