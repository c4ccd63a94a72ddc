#pragma once
// What the bench sink keeps for `myoflow bench latency` (sink parameter records=<folder>):
//   <folder>/records.csv  every message's trace, as it arrives (trace_records.hpp)
//   <folder>/stages.csv   at the end, each stage's counters from its latest StageStats, one line
//                         per port, plus the sink's own input:
//     stage_id,node,final,topic,direction,shared_memory,messages,dropped,gaps,out_of_order,uptime_ns,cpu_ns
//     final: 1 if that stage's last StageStats said "stopped" (its counts are its totals),
//            0 if the stage was still running when the sink ended (counts up to a second old).
//     out_of_order is known for the sink's own input only (0 elsewhere).
//     uptime_ns, cpu_ns: the stage process's age and CPU time (all threads) at that StageStats,
//            the same on each of its ports' lines; cpu_ns / uptime_ns is its CPU share.
//
// Memory is fixed after construction: record() writes through a 1 MiB stdio buffer and neither
// allocates nor throws; a failed write is counted (write_errors()) and reported by finish().
// Not thread-safe.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "myoflow/schemas.hpp"
#include "myoflow/sink/trace_records.hpp"

namespace myoflow::sink {

class TraceRecorder {
 public:
  /// Creates the folder and records.csv. Throws Error(unavailable) naming the path if it cannot.
  explicit TraceRecorder(std::string folder);
  ~TraceRecorder();
  TraceRecorder(const TraceRecorder&) = delete;
  TraceRecorder& operator=(const TraceRecorder&) = delete;

  void record(const msg::Header& h, std::int64_t t_arrival_ns, bool payload) noexcept;
  /// Keeps s as its stage's latest counters (up to max_stages stages; more are counted as ignored).
  void note(const msg::StageStats& s) noexcept;
  /// True once every stage noted, except `self`, has said it stopped.
  bool all_stopped(std::uint32_t self) const noexcept;

  struct Own {  // the sink's own input, which its StageStats would report a second late
    std::uint32_t stage_id = 0;
    std::string node, topic;
    std::uint64_t messages = 0, dropped = 0, gaps = 0, out_of_order = 0;
    std::int64_t uptime_ns = 0, cpu_ns = 0;
  };
  /// Closes records.csv and writes stages.csv. Throws Error(unavailable) if a write failed.
  void finish(const Own& own);

  std::uint64_t records() const noexcept { return records_; }
  std::uint64_t write_errors() const noexcept { return write_errors_; }
  static constexpr std::size_t max_stages = 64;

 private:
  std::string folder_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;           // stdio buffer of records.csv
  std::vector<msg::StageStats> stats_; // capacity max_stages, reserved up front
  std::uint64_t records_ = 0, write_errors_ = 0, ignored_stats_ = 0;
};

}  // namespace myoflow::sink
