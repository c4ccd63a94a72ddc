// RouDi killed with SIGKILL in the middle of a run. iceoryx 2.0 clients cannot reconnect (their
// data may still flow over the orphaned segments, but no new connection ever forms), so:
// - stages notice that the RouDi they registered with is gone, say so, and exit with 75 (start
//   me again) within a second or so: they neither hang nor spin;
// - a launcher that started RouDi notices at once, starts a new RouDi and every node again, and
//   the graph runs to its end;
// - a RouDi wedged by a client that died holding a port's mutex (it neither exits nor answers)
//   is noticed by the launcher from its discovery thread and replaced the same way.

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

const char* graph = R"(graph: fault-roudi-kill
settings: { roudi: auto }
nodes:
  - id: sink
    stage: sink
    params: { in: features, type: FeatureFrame, in.depth: 64 }
  - id: features
    stage: features
    params: { in: filtered, out: features, sets: tsd, wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { in: raw, out: filtered, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0&gestures=0-3", out: raw, pace: x4 }
)";

}  // namespace

TEST_SUITE("fault.roudi_kill") {

TEST_CASE("stages whose RouDi is killed say so and exit with 75 instead of hanging") {
  Graph g("fault-roudi-stages");
  g.start("sink", {bin("myoflow-sink"), "stage_id=3", "in=filtered", "report_s=0"});
  g.start("filter", {bin("myoflow-filter"), "stage_id=2", "in=raw", "out=filtered", "wait_for_subscribers_s=10"});
  g.start("ingest", {bin("myoflow-ingest"), "stage_id=1", "source=bundled:?split=test", "pace=realtime", "out=raw"});
  std::this_thread::sleep_for(std::chrono::seconds(1));  // data flows
  REQUIRE(::kill(g.roudi.pid(), SIGKILL) == 0);
  for (auto& [name, p] : g.stages) {
    const auto code = p.wait(20);  // a node checks twice a second; a hang would end here
    REQUIRE_MESSAGE(code.has_value(), name << " still runs 20 s after RouDi died");
    const std::string log = read_file(g.dir + "/" + name + ".log");
    CHECK_MESSAGE(*code == 75, name << ": " << log);
    CHECK(log.find("RouDi is gone") != std::string::npos);
    CHECK(log.find("internal error") == std::string::npos);
  }
}

TEST_CASE("a launcher whose RouDi is killed starts a new RouDi and every node, and the graph runs to its end") {
  const std::string dir = fresh_dir("fault-roudi-kill");
  Launch l(dir, write_graph(dir, "roudi-kill", graph), {});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  const pid_t roudi = pid_of("iox-roudi");
  REQUIRE(roudi > 0);
  REQUIRE(::kill(roudi, SIGKILL) == 0);

  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string log = text_of(l.log);
  REQUIRE_MESSAGE(*code == 0, log);
  CHECK(log.find("RouDi (pid " + std::to_string(roudi) + ") died (killed by signal 9)") != std::string::npos);
  CHECK(log.find("started a new RouDi (pid") != std::string::npos);
  for (const char* node : {"sink", "features", "filter", "ingest"})
    CHECK_MESSAGE(count_of(log, std::string(node) + " ready (pid") == 2, node << ":\n" << log);
  // The second run's stream went through to its end with nothing lost on the way.
  check_second_run_complete(l);
}

TEST_CASE("a launcher whose RouDi is wedged by a client that died holding a port's mutex replaces it, and the graph runs to its end") {
  // The probe does on demand what a SIGKILL in the middle of a publish does by chance (a filter
  // killed mid-run: 2 runs of about 155 here): it dies holding its port's mutex, and RouDi blocks
  // on that mutex for good when it removes the dead process 1.5 s later.
  const std::string dir = fresh_dir("fault-roudi-wedge");
  Launch l(dir, write_graph(dir, "roudi-wedge", graph), {});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  const pid_t roudi = pid_of("iox-roudi");
  REQUIRE(roudi > 0);
  ChildProcess::Options po;
  po.stderr_path = dir + "/probe.log";
  auto probe = ChildProcess::spawn({bin("myoflow-fault-probe"), "name=probe", "stage_id=9", "role=die-locked", "topic=wedge"},
                                   po);
  const auto died = probe.wait(20);
  REQUIRE_MESSAGE(died.has_value(), text_of(dir + "/probe.log"));
  REQUIRE_MESSAGE(*died == 128 + SIGKILL, text_of(dir + "/probe.log"));

  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string log = text_of(l.log);
  REQUIRE_MESSAGE(*code == 0, log);
  CHECK(log.find("RouDi (pid " + std::to_string(roudi) + ") is wedged: its discovery thread has been blocked") !=
        std::string::npos);
  CHECK(log.find("started a new RouDi (pid") != std::string::npos);
  for (const char* node : {"sink", "features", "filter", "ingest"})
    CHECK_MESSAGE(count_of(log, std::string(node) + " ready (pid") == 2, node << ":\n" << log);
  check_second_run_complete(l);
}

}  // TEST_SUITE

TEST_SUITE("fault.roudi_kill") {

TEST_CASE("under an external RouDi that is killed and started again every node exits with 75 and is respawned") {
  const std::string dir = fresh_dir("fault-roudi-external");
  auto first = Roudi::start(default_mempools(), dir);  // sets MYOFLOW_IOX_MAX_CHUNK_BYTES for the launch
  std::string text = graph;
  text.replace(text.find("roudi: auto"), 11, "roudi: external");
  Launch l(dir + "/launch", write_graph(dir, "roudi-external", text), {});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  REQUIRE(::kill(first.pid(), SIGKILL) == 0);
  for (int i = 0; i < 100 && !first.exited(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(first.exited().has_value());
  // What a service manager does: a new RouDi, a moment later.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  fs::create_directories(dir + "/second");
  auto second = Roudi::start(default_mempools(), dir + "/second");

  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string log = text_of(l.log);
  REQUIRE_MESSAGE(*code == 0, log);
  for (const char* node : {"sink", "features", "filter", "ingest"}) {
    CHECK_MESSAGE(log.find(std::string(node) + " exited with 75 (its RouDi went away): respawn 1") != std::string::npos,
                  node << ":\n" << log);
    CHECK(count_of(log, std::string(node) + " ready (pid") == 2);
  }
  CHECK(last_report(l.node_out("sink")).find("stopped before end of stream") == std::string::npos);
  CHECK(l.node_out("sink").find("sink: ") != std::string::npos);
  second.stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
}

}  // TEST_SUITE
