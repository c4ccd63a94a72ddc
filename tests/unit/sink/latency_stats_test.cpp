#include "myoflow/sink/latency_stats.hpp"
#include "myoflow/runtime/quantile.hpp"

#include <doctest/doctest.h>

#include <numeric>

#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {
// Message i through stages 1 -> 2 with durations that grow with i, arriving at a sink.
sink::TraceRecord record(int i, std::int64_t t) {
  msg::Header a{}, b{};
  start_trace(a, 1, t, -1, 1, t);
  finish_trace(a, 1, t + 1'000 + i);              // compute of 1: 1000 + i ns
  continue_trace(b, a, 2, t + 1'000 + i + 20'000);  // hop 1 -> 2: 20 µs
  finish_trace(b, 2, t + 1'000 + i + 20'000 + 3 * i);
  return sink::make_record(b, t + 1'000 + i + 20'000 + 3 * i + 5'000, true);
}
}  // namespace

TEST_SUITE("sink.latency_stats") {

TEST_CASE("nearest-rank quantiles of 1..1000 are measured values: p50 500, p99 990, p99.9 999") {
  std::vector<std::int64_t> v(1000);
  std::iota(v.begin(), v.end(), 1);
  const auto q = sink::quantiles(v);
  CHECK(q.count == 1000);
  CHECK(q.min == 1);
  CHECK(q.p50 == 500);
  CHECK(q.p90 == 900);
  CHECK(q.p99 == 990);
  CHECK(q.p999 == 999);
  CHECK(q.max == 1000);
  CHECK(q.mean == doctest::Approx(500.5));
  CHECK(runtime::nearest_rank(std::vector<std::int64_t>{}, 0.5) == 0);
  CHECK(runtime::nearest_rank(std::vector<std::int64_t>{7, 9}, 0.5) == 7);
  CHECK(runtime::nearest_rank(std::vector<std::int64_t>{7, 9}, 0.51) == 9);
  std::vector<std::int64_t> hundred(100);
  std::iota(hundred.begin(), hundred.end(), 1);
  CHECK(runtime::nearest_rank(hundred, 0.999) == 100);  // fewer than 1000 values: p99.9 is the max
}

TEST_CASE("a run is cut into compute and hop series whose per-message sums equal end to end") {
  std::vector<sink::TraceRecord> rs;
  for (int i = 0; i < 200; ++i) rs.push_back(record(i, 1'000'000'000 + 50'000'000LL * i));
  auto marker = rs.back();
  marker.payload = false;
  rs.push_back(marker);
  auto broken = rs.front();
  broken.trace[1].t_out_ns = 0;
  rs.push_back(broken);
  const auto run = sink::analyse(rs, {{1, "ingest"}, {2, "filter"}}, "sink", 0);
  CHECK(run.records == 202);
  CHECK(run.messages == 200);
  CHECK(run.markers == 1);
  CHECK(run.incomplete == 1);
  CHECK(run.sum_mismatches == 0);
  CHECK(run.max_abs_residual_ns == 0);
  REQUIRE(run.series.size() == 5);
  CHECK(run.series[0].name == "ingest");
  CHECK(run.series[1].name == "ingest -> filter");
  CHECK(run.series[3].name == "filter -> sink");
  CHECK(run.series[4].kind == "end to end");
  CHECK(sink::quantiles(run.series[1].ns).max == 20'000);
  CHECK(sink::quantiles(run.series[0].ns).p50 == 1'099);
  // 200 messages 50 ms apart: 199 intervals over 9.95 s.
  CHECK(run.throughput_hz() == doctest::Approx(20.0));
  // The medians do not add up (each is another message's), the sums per message do.
  std::int64_t sum_of_p50 = 0;
  for (std::size_t i = 0; i < 4; ++i) sum_of_p50 += sink::quantiles(run.series[i].ns).p50;
  CHECK(sum_of_p50 == sink::quantiles(run.series[4].ns).p50);  // here equal: every series grows with i
}

TEST_CASE("each message's series values are the live report's compute_ns and hop_ns of its header") {
  // The bench cuts a message where the sink's live table (LatencyReport) does: runtime's
  // compute_ns and hop_ns. Rebuild the header from the record and compare, message by message.
  std::vector<sink::TraceRecord> rs;
  for (int i = 0; i < 20; ++i) rs.push_back(record(i, 3'000'000'000LL + 7'000'000LL * i));
  for (const auto& r : rs) {
    msg::Header h{};
    h.n_trace = r.n_trace;
    for (std::uint32_t i = 0; i < r.n_trace; ++i) {
      h.trace[i].stage_id = r.trace[i].stage_id;
      h.trace[i].t_in_ns = r.trace[i].t_in_ns;
      h.trace[i].t_out_ns = r.trace[i].t_out_ns;
    }
    const auto b = sink::breakdown(r);
    std::int64_t sum = 0;
    for (std::uint32_t i = 0; i < r.n_trace; ++i) {
      CHECK(b.compute_ns[i] == compute_ns(h, i));
      CHECK(b.hop_ns[i] == hop_ns(h, i, r.t_arrival_ns));
      sum += compute_ns(h, i) + hop_ns(h, i, r.t_arrival_ns);
    }
    CHECK(sum == r.t_arrival_ns - h.trace[0].t_in_ns);
  }
}

TEST_CASE("the CSV and Markdown name each series, and the second run comes with ratios") {
  std::vector<sink::TraceRecord> a, b;
  for (int i = 0; i < 10; ++i) {
    a.push_back(record(i, 1'000'000'000LL * i));
    b.push_back(record(2 * i, 1'000'000'000LL * i));
  }
  const auto ra = sink::analyse(a, {{1, "ingest"}, {2, "filter"}}, "sink", 0);
  const auto rb = sink::analyse(b, {{1, "ingest"}, {2, "filter"}}, "sink", 0);
  const std::string csv = sink::results_csv({{"normal", &ra}, {"stress", &rb}});
  CHECK(csv.rfind("run,kind,name,count,min_us,p50_us,p90_us,p99_us,p999_us,max_us,mean_us\n", 0) == 0);
  CHECK(csv.find("normal,hop,ingest -> filter,10,20.000,20.000,20.000,20.000,20.000,20.000,20.000\n") != std::string::npos);
  CHECK(csv.find("stress,end to end,end to end,10,") != std::string::npos);
  const std::string md = sink::markdown_table({{"normal", &ra}, {"stress", &rb}});
  CHECK(md.find("| hop | ingest -> filter | 10 | 20.0 | 20.0 | 20.0 | 20.0 | 20.0 | 20.0 | 20.0 | 20.0 | 20.0 | 1.00 | 1.00 | 1.00 |") !=
        std::string::npos);
  CHECK(md.find("stress p99.9 µs") != std::string::npos);
}

}  // TEST_SUITE
