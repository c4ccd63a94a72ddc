#include "myoflow/sink/latency_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "myoflow/runtime/quantile.hpp"

namespace myoflow::sink {

Quantiles quantiles(const std::vector<std::int64_t>& sorted) noexcept {
  Quantiles q;
  q.count = sorted.size();
  if (sorted.empty()) return q;
  q.min = sorted.front();
  q.p50 = runtime::nearest_rank(sorted, 0.5);
  q.p90 = runtime::nearest_rank(sorted, 0.9);
  q.p99 = runtime::nearest_rank(sorted, 0.99);
  q.p999 = runtime::nearest_rank(sorted, 0.999);
  q.max = sorted.back();
  long double sum = 0;
  for (const auto v : sorted) sum += static_cast<long double>(v);
  q.mean = static_cast<double>(sum / static_cast<long double>(sorted.size()));
  return q;
}

double RunLatency::throughput_hz() const noexcept {
  const double s = span_s();
  return messages > 1 && s > 0 ? static_cast<double>(messages - 1) / s : 0.0;
}

const LatencySeries* RunLatency::find(const std::string& name) const noexcept {
  for (const auto& s : series)
    if (s.name == name) return &s;
  return nullptr;
}

namespace {

std::vector<std::uint16_t> path_of(const TraceRecord& r) {
  std::vector<std::uint16_t> p;
  for (std::uint32_t i = 0; i < r.n_trace; ++i) p.push_back(r.trace[i].stage_id);
  return p;
}

std::string name_of(const std::map<std::uint16_t, std::string>& names, std::uint16_t id) {
  const auto it = names.find(id);
  return it != names.end() ? it->second : fmt::format("stage {}", id);
}

}  // namespace

RunLatency analyse(const std::vector<TraceRecord>& records, const std::map<std::uint16_t, std::string>& names,
                   const std::string& sink, std::int64_t tolerance_ns) {
  RunLatency run;
  run.records = records.size();
  // The path most messages took (a graph normally has one path to its sink).
  std::map<std::vector<std::uint16_t>, std::uint64_t> paths;
  for (const auto& r : records)
    if (r.payload && breakdown(r).complete) ++paths[path_of(r)];
  std::uint64_t best = 0;
  for (const auto& [p, n] : paths)
    if (n > best) {
      best = n;
      run.path = p;
    }
  const std::size_t depth = run.path.size();
  run.series.resize(2 * depth + 1);
  for (std::size_t i = 0; i < depth; ++i) {
    const std::string stage = name_of(names, run.path[i]);
    run.series[2 * i] = {"compute", stage, {}};
    run.series[2 * i + 1] = {"hop", stage + " -> " + (i + 1 < depth ? name_of(names, run.path[i + 1]) : sink), {}};
  }
  run.series[2 * depth] = {"end to end", "end to end", {}};
  for (auto& s : run.series) s.ns.reserve(records.size());

  bool first = true;
  for (const auto& r : records) {
    if (!r.payload) {
      ++run.markers;
      continue;
    }
    const Breakdown b = breakdown(r);
    if (!b.complete) {
      ++run.incomplete;
      continue;
    }
    if (path_of(r) != run.path) {
      ++run.other_path;
      continue;
    }
    ++run.messages;
    if (first) run.first_arrival_ns = r.t_arrival_ns;
    first = false;
    run.last_arrival_ns = r.t_arrival_ns;
    for (std::size_t i = 0; i < depth; ++i) {
      run.series[2 * i].ns.push_back(b.compute_ns[i]);
      run.series[2 * i + 1].ns.push_back(b.hop_ns[i]);
    }
    run.series[2 * depth].ns.push_back(b.end_to_end_ns);
    const std::int64_t residual = std::llabs(b.residual_ns());
    run.max_abs_residual_ns = std::max(run.max_abs_residual_ns, residual);
    if (residual > tolerance_ns) ++run.sum_mismatches;
  }
  for (auto& s : run.series) std::sort(s.ns.begin(), s.ns.end());
  return run;
}

namespace {
double us(std::int64_t ns) { return static_cast<double>(ns) / 1e3; }
double ratio(std::int64_t a, std::int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; }
}  // namespace

std::string results_csv(const std::vector<NamedRun>& runs) {
  std::string out = "run,kind,name,count,min_us,p50_us,p90_us,p99_us,p999_us,max_us,mean_us\n";
  for (const auto& [name, run] : runs)
    for (const auto& s : run->series) {
      const Quantiles q = quantiles(s.ns);
      out += fmt::format("{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", name, s.kind, s.name, q.count,
                         us(q.min), us(q.p50), us(q.p90), us(q.p99), us(q.p999), us(q.max), q.mean / 1e3);
    }
  return out;
}

std::string markdown_table(const std::vector<NamedRun>& runs) {
  if (runs.empty()) return {};
  const RunLatency& a = *runs[0].run;
  const RunLatency* b = runs.size() > 1 ? runs[1].run : nullptr;
  std::string out = "| | what | count | p50 µs | p90 µs | p99 µs | p99.9 µs | max µs |";
  std::string rule = "|---|---|---:|---:|---:|---:|---:|---:|";
  if (b != nullptr) {
    const std::string& n = runs[1].name;
    out += fmt::format(" {0} p50 µs | {0} p99 µs | {0} p99.9 µs | {0} max µs | p50 × | p99 × | p99.9 × |", n);
    rule += "---:|---:|---:|---:|---:|---:|---:|";
  }
  out += "\n" + rule + "\n";
  for (const auto& s : a.series) {
    const Quantiles q = quantiles(s.ns);
    out += fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} |", s.kind, s.name, q.count, us(q.p50),
                       us(q.p90), us(q.p99), us(q.p999), us(q.max));
    if (b != nullptr) {
      const LatencySeries* other = b->find(s.name);
      if (other != nullptr && other->kind == s.kind) {
        const Quantiles o = quantiles(other->ns);
        out += fmt::format(" {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.2f} | {:.2f} | {:.2f} |", us(o.p50), us(o.p99),
                           us(o.p999), us(o.max), ratio(o.p50, q.p50), ratio(o.p99, q.p99), ratio(o.p999, q.p999));
      } else {
        out += " | | | | | | |";
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace myoflow::sink
