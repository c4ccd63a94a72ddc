// The launcher killed with SIGKILL, and RouDi with it (what an OOM kill or `kill -9` of the
// process group does): the nodes that can notice (RouDi gone) exit by themselves; one that is
// hung (stopped, here) stays. The next launch of the graph finds what the killed one left —
// its state file, the hung node, RouDi's shared-memory segments, sockets and locks, the nodes'
// iceoryx files — removes it, says what it removed, and runs the graph to its end.
// (A launcher killed alone, with RouDi and its nodes left running, is the integration test
// "after a kill -9 of the launcher the next launch stops what it left running and says so".)

#include <sys/wait.h>

#include <atomic>

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

const char* graph = R"(graph: fault-launcher-kill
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
    params: { source: "bundled:?split=test&cycles=0&gestures=0-1", out: raw, pace: x4 }
)";

}  // namespace

TEST_SUITE("fault.launcher_kill") {

TEST_CASE("after the launcher and RouDi are killed the next launch removes the stale processes, segments and files and says so") {
  const std::string dir = fresh_dir("fault-launcher-kill");
  const std::string file = write_graph(dir, "launcher-kill", graph);
  Launch first(dir + "/first", file, {"ingest.pace=realtime"});
  REQUIRE_MESSAGE(first.wait_ready("ingest"), text_of(first.log));
  const pid_t roudi = pid_of("iox-roudi"), sink = pid_of("myoflow-sink");
  REQUIRE(roudi > 0);
  REQUIRE(sink > 0);
  std::vector<pid_t> orphans = {roudi};
  for (const char* node : {"myoflow-ingest", "myoflow-filter", "myoflow-features"}) orphans.push_back(pid_of(node));
  ::kill(sink, SIGSTOP);  // hung: it will notice nothing
  first.process.signal(SIGKILL);
  REQUIRE(first.process.wait(10).has_value());
  ::kill(roudi, SIGKILL);
  // The other nodes notice that their RouDi is gone and exit by themselves (75): none hangs.
  for (int i = 0; i < 200; ++i) {
    if (processes("myoflow").size() == 1) break;  // the stopped sink only
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  REQUIRE(processes("myoflow").size() == 1);
  // This test is pid 1 of its namespace, where the orphans went: reap them as init would.
  for (const pid_t pid : orphans) ::waitpid(pid, nullptr, WNOHANG);
  for (const char* node : {"ingest", "filter", "features"})
    CHECK_MESSAGE(first.node_log(node).find("RouDi is gone") != std::string::npos, node);
  CHECK(fs::exists("/dev/shm/iceoryx_mgmt"));  // what the killed RouDi left
  CHECK(fs::exists("/tmp/roudi"));
  CHECK(fs::exists("/tmp/myoflow-launch/fault_launcher_kill.state"));

  // The hung sink is the next launch's to kill; reap it then, as init would.
  std::atomic<bool> reaped{false};
  std::thread reaper([&] {
    for (int i = 0; i < 6000 && ::waitpid(sink, nullptr, WNOHANG) == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    reaped = true;
  });
  Launch second(dir + "/second", file, {});
  const auto code = second.process.wait(120);
  reaper.join();
  CHECK(reaped);
  REQUIRE_MESSAGE(code.has_value(), second.state());
  const std::string log = text_of(second.log);
  REQUIRE_MESSAGE(*code == 0, log);
  CHECK(log.find("removed node sink (pid " + std::to_string(sink) + "), left running by an earlier launch") !=
        std::string::npos);
  CHECK(log.find("removed what a killed RouDi left (shared-memory segments, socket, locks): /dev/shm/iceoryx_mgmt") !=
        std::string::npos);
  CHECK(log.find("/tmp/roudi,") != std::string::npos);
  CHECK(std::regex_search(log, std::regex(R"(removed \d+ stale iceoryx socket/lock file\(s\) of killed processes)")));
  CHECK(second.node_out("sink").find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
  CHECK(processes("iox-roudi").empty());
  CHECK_FALSE(fs::exists("/tmp/myoflow-launch/fault_launcher_kill.state"));
  CHECK_FALSE(fs::exists("/dev/shm/iceoryx_mgmt"));  // the second RouDi removed its own at its end
}

}  // TEST_SUITE
