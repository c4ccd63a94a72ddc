#include "myoflow/runtime/trace.hpp"

#include <algorithm>

namespace myoflow::runtime {
namespace {
void append(msg::Header& h, std::uint16_t stage_id, std::int64_t t_in_ns) noexcept {
  if (h.n_trace >= msg::max_trace) return;
  h.trace[h.n_trace] = msg::TraceEntry{stage_id, 0, 0, t_in_ns, 0};
  ++h.n_trace;
}
}  // namespace

void start_trace(msg::Header& out, std::uint32_t stream_id, std::int64_t source_time_ns, std::int32_t label,
                 std::uint16_t stage_id, std::int64_t t_in_ns) noexcept {
  out = msg::Header{};
  out.schema_version = msg::schema_version;
  out.stream_id = stream_id;
  out.source_time_ns = source_time_ns;
  out.label = label;
  append(out, stage_id, t_in_ns);
}

void continue_trace(msg::Header& out, const msg::Header& in, std::uint16_t stage_id, std::int64_t t_in_ns) noexcept {
  out.schema_version = msg::schema_version;
  out.stream_id = in.stream_id;
  out.source_time_ns = in.source_time_ns;
  out.label = in.label;
  out.flags = in.flags;
  out.session_id = in.session_id;
  out.recording_id = in.recording_id;
  out.n_trace = std::min(in.n_trace, msg::max_trace);
  std::copy_n(in.trace, out.n_trace, out.trace);
  append(out, stage_id, t_in_ns);
}

std::int64_t finish_trace(msg::Header& h, std::uint16_t stage_id, std::int64_t t_out_ns) noexcept {
  if (h.n_trace == 0 || h.n_trace > msg::max_trace) return -1;
  msg::TraceEntry& e = h.trace[h.n_trace - 1];
  if (e.stage_id != stage_id || e.t_out_ns != 0) return -1;
  e.t_out_ns = t_out_ns;
  return t_out_ns - e.t_in_ns;
}

std::int64_t hop_ns(const msg::Header& h, std::uint32_t i, std::int64_t t_arrival_ns) noexcept {
  const std::uint32_t n = std::min(h.n_trace, msg::max_trace);
  if (i >= n || h.trace[i].t_out_ns == 0) return -1;
  const std::int64_t next_in = (i + 1 < n) ? h.trace[i + 1].t_in_ns : t_arrival_ns;
  return next_in - h.trace[i].t_out_ns;
}

std::int64_t compute_ns(const msg::Header& h, std::uint32_t i) noexcept {
  const std::uint32_t n = std::min(h.n_trace, msg::max_trace);
  if (i >= n || h.trace[i].t_out_ns == 0) return -1;
  return h.trace[i].t_out_ns - h.trace[i].t_in_ns;
}

}  // namespace myoflow::runtime
