#pragma once
// Exact latency statistics of one run from its raw trace records (trace_records.hpp), for
// `myoflow bench latency`: per stage (compute), per hop (transport) and end to end, each the
// full list of per-message durations, so quantiles are exact order statistics rather than
// histogram buckets (LatencyHistogram is within 1.6 %, fine for the live table, not for p99.9).
//
// Quantile method: nearest rank — the q-quantile of n sorted values is the value at rank
// ceil(q n) (1-based), the smallest value with at least a fraction q of the values at or below
// it; it is always a measured value. With n values, p99.9 is a distinct order statistic only
// for n >= 1000; below that it is the max (the report says how many values each row has).
//
// Quantiles do not add up: the p50 of the end-to-end time is not the sum of the stages' p50s.
// What adds up is each message's own breakdown (Breakdown::residual_ns() == 0), counted here.
//
// Pure functions; they allocate.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "myoflow/sink/trace_records.hpp"

namespace myoflow::sink {

struct Quantiles {
  std::size_t count = 0;
  std::int64_t min = 0, p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0;
  double mean = 0;
};
/// Count, min, nearest-rank p50..p99.9 (runtime/quantile.hpp), max and mean of sorted values.
Quantiles quantiles(const std::vector<std::int64_t>& sorted) noexcept;

struct LatencySeries {
  std::string kind;   // "compute", "hop" or "end to end"
  std::string name;   // "features", "features -> infer", "end to end"
  std::vector<std::int64_t> ns;  // one per message, sorted ascending
};

struct RunLatency {
  std::vector<std::uint16_t> path;   // stage ids along the trace (the most common one)
  std::vector<LatencySeries> series; // compute 0, hop 0, compute 1, hop 1, ..., end to end
  std::uint64_t records = 0;         // every record read
  std::uint64_t messages = 0;        // summarised: payload, complete trace, on `path`
  std::uint64_t markers = 0;         // end-of-stream markers (no payload): not latency samples
  std::uint64_t incomplete = 0;      // a trace entry without t_out
  std::uint64_t other_path = 0;      // complete, but through other stages than `path`
  std::uint64_t sum_mismatches = 0;  // summarised messages whose stages and hops do not add up
  std::int64_t max_abs_residual_ns = 0;
  std::int64_t first_arrival_ns = 0, last_arrival_ns = 0;
  double span_s() const noexcept { return static_cast<double>(last_arrival_ns - first_arrival_ns) / 1e9; }
  /// Messages per second between the first and the last arrival.
  double throughput_hz() const noexcept;
  const LatencySeries* find(const std::string& name) const noexcept;
};

/// Summarises records; names maps stage ids to node names ("stage <id>" when missing), sink
/// names the end of the last hop. A residual up to tolerance_ns (the clock's resolution) counts
/// as adding up.
RunLatency analyse(const std::vector<TraceRecord>& records, const std::map<std::uint16_t, std::string>& names,
                   const std::string& sink, std::int64_t tolerance_ns);

/// A named run of the benchmark ("normal", "stress").
struct NamedRun {
  std::string name;
  const RunLatency* run;
};

/// results.csv: run,kind,name,count,min_us,p50_us,p90_us,p99_us,p999_us,max_us,mean_us — a line
/// per series per run.
std::string results_csv(const std::vector<NamedRun>& runs);

/// A Markdown table, one row per series: count, p50, p90, p99, p99.9, max (µs) for the first run,
/// and, with a second run, its p50, p99, p99.9 and max beside them with the ratios second/first.
std::string markdown_table(const std::vector<NamedRun>& runs);

}  // namespace myoflow::sink
