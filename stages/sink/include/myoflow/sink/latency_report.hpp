#pragma once
// Per-stage and per-hop latency from the traces the data carries (DESIGN section 9): for each
// position of the trace, the stage's compute time (t_out - t_in) and the hop after it (to the
// next stage's t_in, or to the arrival here); end to end is arrival minus the first t_in.
// Fixed memory; record() does not allocate. Not thread-safe.

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::sink {

class LatencyReport {
 public:
  void record(const msg::Header& h, std::int64_t t_arrival_ns) noexcept;
  /// A human name for a stage id (from StageStats); unnamed stages print as "stage <id>".
  void name_stage(std::uint16_t stage_id, std::string name);

  std::uint64_t messages() const noexcept { return messages_; }
  const runtime::LatencyHistogram& end_to_end() const noexcept { return end_to_end_; }
  const runtime::LatencyHistogram& compute(std::uint32_t i) const noexcept { return compute_[i]; }
  const runtime::LatencyHistogram& hop(std::uint32_t i) const noexcept { return hop_[i]; }
  std::uint32_t depth() const noexcept { return depth_; }  // trace positions seen
  std::uint16_t stage_at(std::uint32_t i) const noexcept { return stage_ids_[i]; }
  std::string stage_name(std::uint16_t id) const;

  /// A table: count, p50, p90, p99, max in µs per stage, per hop (the last one to `sink_name`),
  /// and end to end.
  std::string table(const std::string& sink_name) const;

 private:
  std::array<runtime::LatencyHistogram, msg::max_trace> compute_{};
  std::array<runtime::LatencyHistogram, msg::max_trace> hop_{};
  std::array<std::uint16_t, msg::max_trace> stage_ids_{};
  runtime::LatencyHistogram end_to_end_;
  std::map<std::uint16_t, std::string> names_;
  std::uint32_t depth_ = 0;
  std::uint64_t messages_ = 0;
};

}  // namespace myoflow::sink
