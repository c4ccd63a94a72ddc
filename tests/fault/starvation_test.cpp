// Starvation: the classification graph runs to its end while CPU hogs (busy loops this test
// starts, at the normal priority any other program would have) keep its CPU busy. The live
// stages run SCHED_FIFO (sched.policy=fifo) and RouDi at settings.roudi_priority, so a hog
// cannot keep a stage's iceoryx keep-alive from going out: RouDi must declare no one dead, no
// stage may abort or be restarted, and every message must arrive.
// The hogs and the stages share CPU 0 only (sched.cpus, and the hogs' affinity), four hogs deep:
// on a 2-core machine that is a load of 4 on the graph's core, and the other core stays free for
// the tests that ctest runs beside this one.

#include <fmt/format.h>

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

std::string graph(const std::string& model) {
  const char* live = "sched.policy: fifo, sched.priority: 10, sched.cpus: \"0\"";
  return fmt::format(R"(graph: fault-starvation
settings: {{ roudi: auto, roudi_priority: 20 }}
nodes:
  - id: sink
    stage: sink
    params: {{ {0}, in: predictions, type: Prediction, in.depth: 64, in.overflow: block }}
  - id: infer
    stage: infer
    params: {{ {0}, in: features, out: predictions, model_file: "{1}", in.depth: 64, in.overflow: block,
              out.overflow: block, wait_for_subscribers_s: 10 }}
  - id: features
    stage: features
    params: {{ {0}, in: filtered, out: features, sets: tsd, in.depth: 64, in.overflow: block, out.overflow: block,
              wait_for_subscribers_s: 10 }}
  - id: filter
    stage: filter
    params: {{ {0}, in: raw, out: filtered, in.depth: 64, in.overflow: block, out.overflow: block,
              wait_for_subscribers_s: 10 }}
  - id: ingest
    stage: ingest
    params: {{ {0}, source: "synthetic:?channels=10&rate_hz=1000&duration_s=24", out: raw, out.overflow: block,
              pace: x2 }}
)",
                     live, model);
}

}  // namespace

TEST_SUITE("fault.starvation") {

TEST_CASE("under CPU hogs on its core the graph runs to its end, and RouDi declares no stage dead") {
  const std::string dir = fresh_dir("fault-starvation");
  const std::string model = fit_lda(dir);

  std::vector<ChildProcess> hogs;  // killed when they go out of scope, as isolate.sh would if this test died
  for (int i = 0; i < 4; ++i)
    hogs.push_back(ChildProcess::spawn({"taskset", "-c", "0", "sh", "-c", "while :; do :; done"}, {}));

  Launch l(dir, write_graph(dir, "starvation", graph(model)), {"--quiet"});
  const auto code = l.process.wait(180);
  double hog_cpu = 0;
  for (auto& h : hogs) hog_cpu += cpu_seconds(h.pid());
  for (auto& h : hogs) h.stop(0);
  REQUIRE_MESSAGE(code.has_value(), "the graph did not end within 180 s under the hogs");
  CHECK_MESSAGE(*code == 0, text_of(l.log));
  MESSAGE("the hogs used " << hog_cpu << " CPU-s while the graph ran");
  CHECK(hog_cpu > 5);  // they really competed for the core: the test tests something

  const std::string roudi = text_of(l.work + "/roudi.log");
  CHECK_MESSAGE(roudi.find("not responding") == std::string::npos, roudi);
  for (const char* node : {"ingest", "filter", "features", "infer", "sink"}) {
    CAPTURE(node);
    const std::string log = l.node_log(node);
    CHECK(log.find("CHUNK_LOCKING") == std::string::npos);
    // Where SCHED_FIFO is not allowed (no CAP_SYS_NICE) the stage says so and runs as started:
    // the graph must still end, but the priority itself is then not what is tested.
    if (log.find("SCHED_FIFO priority 10 refused") != std::string::npos)
      MESSAGE(node << " could not run at SCHED_FIFO here: " << log);
    else
      CHECK(match(log, "(ready: [^\n]*)").find("SCHED_FIFO priority 10") != std::string::npos);
    CHECK(count_of(log, "ready: ") == 1);                           // started once: no respawn
  }
  const std::string report = last_report(l.node_out("sink"));
  CHECK_MESSAGE(report.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos, report);
  CHECK(report.find("stopped before end of stream") == std::string::npos);
}

}  // TEST_SUITE
