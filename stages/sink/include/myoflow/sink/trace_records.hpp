#pragma once
// Raw per-message trace records: what the bench sink writes (records=<folder>) so that a
// latency report can be recomputed exactly, and checked, message by message.
//
// records.csv, one line per message that reached the sink, in arrival order; times are
// CLOCK_MONOTONIC ns of the sink's host (every stage of a one-host graph stamps the same clock):
//
//   seq,stream_id,session_id,recording_id,label,flags,payload,source_time_ns,t_arrival_ns,n_trace,
//   stage_0,t_in_0,t_out_0, ..., stage_7,t_in_7,t_out_7
//
//   seq .. flags   the message header (flags: FLAG_* bits, 1 = end of stream)
//   payload        1 if the message carries data, 0 for an end-of-stream marker (no windows)
//   n_trace        used trace entries; entries past it are written as 0,0,0
//   t_in_i/t_out_i entry i of the trace (t_out 0: the stage never stamped it)
//
// The stamps telescope: for every message whose entries are all stamped,
//   sum over i of (t_out_i - t_in_i) + (t_in_{i+1} - t_out_i)   [the last hop ends at t_arrival]
//   == t_arrival - t_in_0   exactly, in integer ns (breakdown() below).
//
// format_record() neither allocates nor throws (the sink calls it per message); reading is for
// tools and tests and throws Error(data) naming file:line.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "myoflow/schemas.hpp"

namespace myoflow::sink {

struct TraceRecord {
  struct Entry {
    std::uint16_t stage_id = 0;
    std::int64_t t_in_ns = 0;
    std::int64_t t_out_ns = 0;
  };
  std::uint64_t seq = 0;
  std::uint32_t stream_id = 0, session_id = 0, recording_id = 0;
  std::int32_t label = -1;
  std::uint32_t flags = 0;
  bool payload = true;
  std::int64_t source_time_ns = 0;
  std::int64_t t_arrival_ns = 0;
  std::uint32_t n_trace = 0;  // <= msg::max_trace
  std::array<Entry, msg::max_trace> trace{};
};

/// The record of a message with header h taken at t_arrival_ns.
TraceRecord make_record(const msg::Header& h, std::int64_t t_arrival_ns, bool payload) noexcept;

/// The first line of records.csv (with its newline).
const char* records_csv_header() noexcept;
/// Longest line format_record() writes, newline included.
inline constexpr std::size_t max_record_chars = 64 + 10 * 21 + msg::max_trace * 3 * 21;
/// Writes r as one CSV line with its newline into buf; returns the characters written (0 if
/// capacity is too small).
std::size_t format_record(const TraceRecord& r, char* buf, std::size_t capacity) noexcept;
/// Parses one line (no newline). Throws Error(data) saying which field is wrong.
TraceRecord parse_record(const std::string& line);
/// Every record of a records.csv; throws Error(data) naming path:line, or if unreadable.
std::vector<TraceRecord> read_records_csv(const std::string& path);

/// One message's latency, cut where its stamps are: compute of entry i, the hop after entry i
/// (to entry i + 1's t_in, the last to the arrival), and end to end (arrival - first t_in).
struct Breakdown {
  std::uint32_t n = 0;
  std::array<std::int64_t, msg::max_trace> compute_ns{};
  std::array<std::int64_t, msg::max_trace> hop_ns{};
  std::int64_t end_to_end_ns = 0;
  bool complete = false;  // every entry stamped (t_out != 0) and n >= 1
  /// end to end minus the sum of every compute and hop; 0 for a complete trace on one clock.
  std::int64_t residual_ns() const noexcept;
};
Breakdown breakdown(const TraceRecord& r) noexcept;

}  // namespace myoflow::sink
