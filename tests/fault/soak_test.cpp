// Sustained load: the whole classification graph (ingest -> filter -> features -> infer -> sink,
// relabel and a latency watch beside the sink) at 10x real time for MYOFLOW_SOAK_S seconds
// (default 60, the CI soak; e.g. MYOFLOW_SOAK_S=3600 for a nightly or bench run:
//   MYOFLOW_SOAK_S=3600 tests/isolate.sh build/bin/myoflow_fault_tests -tc='*soak*'
// ). Every second the test samples each stage's resident memory (VmRSS); the watch reports the
// end-to-end latency of each 2-second interval. After a warm-up (the first fifth), memory must
// not grow and latency must not drift: the last third is compared with the first third, each by
// its median, with bounds generous enough for a 2-core machine shared with builds (the p99 of
// an interval moves by milliseconds under such load: it is reported, not held).
// The stream is a session of 60 s of signal per synthetic "day": relabel keeps every row of a
// sequence until it ends (the heuristic's tail rule needs the whole sequence's median: 8 bytes
// per class per window, stability_stream.hpp), so within one endless recording it grows by
// design; across sessions nothing may grow.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include <fmt/format.h>

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

double median(std::vector<double> v) {
  REQUIRE(!v.empty());
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string graph(const std::string& model, int days) {
  return fmt::format(R"(graph: fault-soak
settings: {{ roudi: auto }}
nodes:
  - id: watch
    stage: fault-probe
    params: {{ role: watch, topic: predictions, type: Prediction, topic.depth: 256, interval_s: 2 }}
  - id: sink
    stage: sink
    params: {{ in: predictions, type: Prediction, in.depth: 256, report_s: 5 }}
  - id: relabel
    stage: relabel
    params: {{ in: predictions, out: labels, in.depth: 256, method: heuristic, wait_for_subscribers_s: 0 }}
  - id: infer
    stage: infer
    params: {{ in: features, out: predictions, model_file: "{}", in.depth: 256, wait_for_subscribers_s: 10 }}
  - id: features
    stage: features
    params: {{ in: filtered, out: features, sets: tsd, in.depth: 64, in.overflow: block, wait_for_subscribers_s: 10 }}
  - id: filter
    stage: filter
    params: {{ in: raw, out: filtered, in.depth: 64, in.overflow: block, out.depth: 64, out.overflow: block,
              wait_for_subscribers_s: 10 }}
  - id: ingest
    stage: ingest
    params: {{ source: "synthetic:?channels=10&rate_hz=1000&duration_s=60&days={}", out: raw, out.depth: 64, out.overflow: block,
              pace: x10 }}
)",
                     model, days);
}

}  // namespace

TEST_SUITE("fault.soak") {

TEST_CASE("a soak of the whole graph at 10x real time shows no memory growth and no latency drift") {
  const char* env = std::getenv("MYOFLOW_SOAK_S");
  const double soak_s = env != nullptr ? std::atof(env) : 60.0;
  REQUIRE(soak_s >= 30);
  const std::string dir = fresh_dir("fault-soak");
  const std::string model = fit_lda(dir);
  const int days = std::max(1, static_cast<int>(std::lround(soak_s * 10 / 60)));  // sessions of 60 s of signal
  Launch l(dir, write_graph(dir, "soak", graph(model, days)), {"--quiet"});

  // RSS of every stage process, once a second, from when the source is running.
  std::map<std::string, std::vector<std::pair<double, double>>> rss;  // name -> (t_s, KiB)
  REQUIRE_MESSAGE(wait_for_text(l.work + "/ingest.log", "source: ", 60), text_of(l.log));
  const std::int64_t t0 = now_ns();
  while (l.process.running()) {
    const double t = static_cast<double>(now_ns() - t0) / 1e9;
    for (const auto& [pid, name] : processes("myoflow-"))
      if (const long kib = rss_kib(pid); kib > 0) rss[name].emplace_back(t, static_cast<double>(kib));
    std::this_thread::sleep_for(std::chrono::seconds(1));
    REQUIRE_MESSAGE(t < soak_s * 2 + 60, "the soak did not end");
  }
  const auto code = l.process.wait(10);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  REQUIRE_MESSAGE(*code == 0, text_of(l.log));
  const double run_s = static_cast<double>(now_ns() - t0) / 1e9;
  MESSAGE("soak: " << run_s << " s wall for " << days * 60 << " s of signal");

  // Memory: after the warm-up, the last third's median is within 10 % + 2 MiB of the first third's.
  CHECK(rss.size() >= 6);
  for (const auto& [name, samples] : rss) {
    std::vector<double> first, last;
    for (const auto& [t, kib] : samples) {
      if (t >= 0.2 * run_s && t < 0.4 * run_s) first.push_back(kib);
      if (t >= 0.67 * run_s && t < 0.95 * run_s) last.push_back(kib);
    }
    if (first.empty() || last.empty()) continue;  // a process that ran only at the start or end
    const double a = median(first), b = median(last);
    MESSAGE(name << ": RSS " << a / 1024 << " MiB after warm-up, " << b / 1024 << " MiB at the end");
    CHECK_MESSAGE(b <= a * 1.10 + 2048, name << " grew from " << a << " KiB to " << b << " KiB");
  }

  // Latency: the median of the intervals' p50, last third against first third (p99 is reported).
  const std::string watch = l.node_out("watch");
  std::vector<std::pair<double, std::pair<double, double>>> intervals;  // t_s, (p50, p99) in µs
  const std::regex line(R"(interval t_s=([0-9.]+) n=(\d+) gaps=\d+ e2e_p50_us=([0-9.]+) e2e_p99_us=([0-9.]+))");
  for (auto it = std::sregex_iterator(watch.begin(), watch.end(), line); it != std::sregex_iterator(); ++it)
    if (std::stoul((*it)[2]) > 0) intervals.push_back({std::stod((*it)[1]), {std::stod((*it)[3]), std::stod((*it)[4])}});
  REQUIRE(intervals.size() >= 10);
  const double span = intervals.back().first;
  std::vector<double> p50_first, p50_last, p99_first, p99_last;
  for (const auto& [t, p] : intervals) {
    if (t >= 0.2 * span && t < 0.4 * span) p50_first.push_back(p.first), p99_first.push_back(p.second);
    if (t >= 0.67 * span) p50_last.push_back(p.first), p99_last.push_back(p.second);
  }
  const double a50 = median(p50_first), b50 = median(p50_last), a99 = median(p99_first), b99 = median(p99_last);
  MESSAGE("end-to-end p50 " << a50 << " us after warm-up, " << b50 << " us at the end; p99 " << a99 << " / " << b99 << " us");
  // A drift (a queue that fills, a stage that falls behind) grows without bound; load from other
  // work on the machine moves the tails by milliseconds, so only the median is held, generously.
  CHECK(b50 <= 3 * a50 + 300);

  // Nothing lost on the way, and the stream went to its end.
  CHECK(l.node_out("sink").find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  CHECK(match(watch, R"(watch: received=\d+ gaps=(\d+))") == "0");
  CHECK(match(watch, R"(watch: received=\d+ gaps=\d+ end=(\d))") == "1");
}

}  // TEST_SUITE
