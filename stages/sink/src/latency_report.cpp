#include "myoflow/sink/latency_report.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "myoflow/runtime/trace.hpp"

namespace myoflow::sink {

void LatencyReport::record(const msg::Header& h, std::int64_t t_arrival_ns) noexcept {
  const std::uint32_t n = std::min(h.n_trace, msg::max_trace);
  if (n == 0) return;
  ++messages_;
  depth_ = std::max(depth_, n);
  for (std::uint32_t i = 0; i < n; ++i) {
    stage_ids_[i] = h.trace[i].stage_id;
    if (const auto c = runtime::compute_ns(h, i); c >= 0) compute_[i].record(c);
    if (const auto d = runtime::hop_ns(h, i, t_arrival_ns); d >= 0) hop_[i].record(d);
  }
  end_to_end_.record(t_arrival_ns - h.trace[0].t_in_ns);
}

void LatencyReport::name_stage(std::uint16_t stage_id, std::string name) { names_[stage_id] = std::move(name); }

std::string LatencyReport::stage_name(std::uint16_t id) const {
  auto it = names_.find(id);
  return it != names_.end() ? it->second : fmt::format("stage {}", id);
}

std::string LatencyReport::table(const std::string& sink_name) const {
  auto row = [](const std::string& what, const runtime::LatencyHistogram& h) {
    return fmt::format("  {:<34} {:>8} {:>9.1f} {:>9.1f} {:>9.1f} {:>9.1f}\n", what, h.count(),
                       static_cast<double>(h.quantile(0.5)) / 1e3, static_cast<double>(h.quantile(0.9)) / 1e3,
                       static_cast<double>(h.quantile(0.99)) / 1e3, static_cast<double>(h.max()) / 1e3);
  };
  std::string out = fmt::format("  {:<34} {:>8} {:>9} {:>9} {:>9} {:>9}   (µs)\n", "", "count", "p50", "p90", "p99", "max");
  for (std::uint32_t i = 0; i < depth_; ++i) {
    const std::string name = stage_name(stage_ids_[i]);
    out += row("compute  " + name, compute_[i]);
    const std::string next = i + 1 < depth_ ? stage_name(stage_ids_[i + 1]) : sink_name;
    out += row("hop      " + name + " -> " + next, hop_[i]);
  }
  out += row("end to end", end_to_end_);
  return out;
}

}  // namespace myoflow::sink
