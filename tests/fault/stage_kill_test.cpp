// A stage killed with SIGKILL in the middle of a run: the launcher respawns it, the stage
// downstream of it counts the gap (its publisher restarted) instead of crashing, the source
// upstream of it goes on publishing, and after the respawn the data reaches the sink again.

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

// The signal graph with a respawning filter. The edges drop the oldest message when a queue is
// full (the default), so no publisher can be held by a dead subscriber.
const char* graph = R"(graph: fault-stage-kill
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
    respawn: on-failure
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: x4 }
)";

}  // namespace

TEST_SUITE("fault.stage_kill") {

TEST_CASE("a filter killed with SIGKILL mid-run is respawned and the features stage counts a gap, not a crash") {
  const std::string dir = fresh_dir("fault-stage-kill");
  Launch l(dir, write_graph(dir, "stage-kill", graph), {"--status-every", "1"});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  // Kill the filter once data flows through the whole graph.
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const pid_t filter = pid_of("myoflow-filter");
  REQUIRE(filter > 0);
  const std::size_t sink_log_at_kill = l.node_log("sink").size();
  ::kill(filter, SIGKILL);

  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string launch_log = text_of(l.log);
  REQUIRE_MESSAGE(*code == 0, launch_log);
  CHECK(launch_log.find("filter exited with 137: respawn 1") != std::string::npos);
  if (launch_log.find(") is wedged: ") != std::string::npos) {
    // The kill landed while the filter held a port's mutex (2 runs of about 155 here): RouDi then
    // blocked on it, and the launcher replaced RouDi and every node (fault.roudi_kill tests this
    // on demand). What must hold then: the graph's second run went through to its end.
    MESSAGE("the kill left a port's mutex locked; RouDi and the graph were started again");
    CHECK(count_of(launch_log, "filter ready (pid") == 3);
    const std::string ingest = l.node_log("ingest");
    const std::string last_run = ingest.substr(ingest.rfind(" ready: "));
    CHECK(match(last_run, R"(published \d+ blocks of (\d+) recordings)") == "11");
    CHECK(match(last_run, R"(of signal, (\d+) dropped\))") == "0");
    check_second_run_complete(l);
    return;
  }
  CHECK(count_of(launch_log, "filter ready (pid") == 2);

  // Downstream: the features stage saw its input's publisher start again, counted it as a gap
  // (in its log and its StageStats, which the launcher's view shows), and went on.
  const std::string features = l.node_log("features");
  CHECK(features.find("topic 'filtered': stream 1 starts again at seq 0, its publisher restarted: counted as a gap") !=
        std::string::npos);
  const std::string view = text_of(l.out);  // the launcher's status lines, the last one per node at the end
  const auto last_features = view.rfind("status features ");
  REQUIRE_MESSAGE(last_features != std::string::npos, view);
  CHECK(std::stoul(match(view.substr(last_features), R"(^[^\n]* gaps=(\d+))")) >= 1);

  // Upstream: the source published its whole stream, refused no loan, and ended cleanly.
  const std::string ingest = l.node_log("ingest");
  CHECK(match(ingest, R"(published \d+ blocks of (\d+) recordings)") == "11");
  CHECK(match(ingest, R"(of signal, (\d+) dropped\))") == "0");

  // After the respawn the data flows again: the sink reports messages arriving after the kill,
  // and its stream ends with the source's end-of-stream marker.
  const std::string after = l.node_log("sink").substr(sink_log_at_kill);
  std::size_t busy_seconds = 0;
  const std::regex rate(R"((\d+) msg/s)");
  for (auto it = std::sregex_iterator(after.begin(), after.end(), rate); it != std::sregex_iterator(); ++it)
    if (std::stoul((*it)[1]) >= 20) ++busy_seconds;
  CHECK_MESSAGE(busy_seconds >= 3, after);
  const std::string report = l.node_out("sink");
  CHECK(report.find("sink: ") != std::string::npos);
  CHECK(report.find("stopped before end of stream") == std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
  CHECK(processes("iox-roudi").empty());
}

TEST_CASE("a filter killed so that its respawn comes after the source's end still gets the end of stream, and the graph ends") {
  // The launcher is held (SIGSTOP) from the kill until ingest reaches its end: the respawned
  // filter subscribes after the last block went by. Ingest holds its end-of-stream marker until a
  // subscriber is back (wait_for_subscribers_s), so the marker reaches the new filter and goes on
  // to the sink; without that wait the new filter waited for an end that had gone to no one.
  const std::string dir = fresh_dir("fault-stage-kill-late");
  Launch l(dir, write_graph(dir, "stage-kill-late", graph), {});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  const pid_t filter = pid_of("myoflow-filter");
  REQUIRE(filter > 0);
  ::kill(l.process.pid(), SIGSTOP);
  ::kill(filter, SIGKILL);
  const bool held = wait_for_text(l.work + "/ingest.log", "end of stream: no subscriber on 'raw'", 60);
  ::kill(l.process.pid(), SIGCONT);
  REQUIRE_MESSAGE(held, l.node_log("ingest"));

  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  REQUIRE_MESSAGE(*code == 0, text_of(l.log));
  CHECK(text_of(l.log).find("filter exited with 137: respawn 1") != std::string::npos);
  const std::string ingest = l.node_log("ingest");
  CHECK(ingest.find("end of stream: a subscriber on 'raw' is back") != std::string::npos);
  CHECK(match(ingest, R"(published \d+ blocks of (\d+) recordings)") == "11");
  CHECK(l.node_out("sink").find("stopped before end of stream") == std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
}

TEST_CASE("on a blocking edge a killed subscriber does not hold its publisher for good and the stream goes on to its end") {
  // The raw edge lossless (overflow: block), as in selfcal.yaml: the killed filter's full queue
  // holds ingest until RouDi's monitoring removes the dead process; then ingest goes on.
  std::string text = graph;
  text.replace(text.find("params: { in: raw, out: filtered,"), 33, "params: { in: raw, in.overflow: block, out: filtered,");
  text.replace(text.find("out: raw, pace: x4"), 18, "out: raw, out.overflow: block, pace: x4");
  const std::string dir = fresh_dir("fault-stage-kill-block");
  Launch l(dir, write_graph(dir, "stage-kill-block", text), {});
  REQUIRE_MESSAGE(l.wait_ready("ingest"), text_of(l.log));
  REQUIRE_MESSAGE(wait_for_text(l.work + "/sink.log", " msg/s", 30), l.node_log("sink"));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const pid_t filter = pid_of("myoflow-filter");
  REQUIRE(filter > 0);
  ::kill(filter, SIGKILL);
  const auto code = l.process.wait(120);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  REQUIRE_MESSAGE(*code == 0, text_of(l.log));
  CHECK(text_of(l.log).find("filter exited with 137: respawn 1") != std::string::npos);
  const std::string ingest = l.node_log("ingest");
  CHECK(match(ingest, R"(published \d+ blocks of (\d+) recordings)") == "11");
  CHECK(l.node_out("sink").find("stopped before end of stream") == std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
}

}  // TEST_SUITE
