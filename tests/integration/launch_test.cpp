// myoflow launch: a graph file runs to its end; a failing required node stops the graph with
// its error; SIGTERM stops everything; nothing the launcher started outlives it.

#include <doctest/doctest.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <thread>

#include "myoflow/runtime/process.hpp"

using namespace myoflow::runtime;

namespace {

struct Launch {
  ChildProcess process;
  std::string out, log, work;
};

Launch start_launch(const std::string& name, std::vector<std::string> args) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("myoflow-launch-" + name)).string();
  std::filesystem::create_directories(dir);
  Launch l{{}, dir + "/launch.out", dir + "/launch.log", dir + "/work"};
  args.insert(args.begin(), {executable_dir() + "/myoflow", "launch"});
  args.insert(args.end(), {"--work-dir", l.work});
  ChildProcess::Options o;
  o.stdout_path = l.out;
  o.stderr_path = l.log;
  l.process = ChildProcess::spawn(args, o);
  return l;
}

// Processes of ours still alive in this (private) PID namespace, other than this test.
int myoflow_processes_left() {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || std::stoi(pid) == getpid()) continue;
    std::string comm, stat;
    try {
      comm = read_file(e.path().string() + "/comm");
      stat = read_file(e.path().string() + "/stat");
    } catch (...) {
      continue;
    }
    // Orphans of a killed launcher end as zombies of this test (pid 1 of its namespace): not running.
    const auto close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size() && stat[close + 2] == 'Z') continue;
    if (comm.rfind("myoflow", 0) == 0 || comm.rfind("iox-roudi", 0) == 0) ++n;
  }
  return n;
}

const std::string graphs = std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/";

}  // namespace

TEST_SUITE("integration.launch") {

TEST_CASE("a graph file runs to its end of stream and the launcher prints the sink's report") {
  auto l = start_launch("signal", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0-1",
                                   "ingest.pace=fast"});
  const auto code = l.process.wait(120);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, read_file(l.log));
  const std::string out = read_file(l.out);
  CHECK(out.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  CHECK(out.find("hop      filter -> features") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

TEST_CASE("a required node that fails stops the graph and the launcher exits with its code") {
  auto l = start_launch("failing", {graphs + "classify.yaml", "infer.model_file=/nonexistent.myom"});
  const auto code = l.process.wait(120);
  REQUIRE(code.has_value());
  CHECK(*code == 65);  // infer: data error, the model file is missing
  CHECK(read_file(l.log).find("node 'infer' did not report ready") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

TEST_CASE("SIGTERM to the launcher stops every node and RouDi and leaves no process behind") {
  auto l = start_launch("sigterm", {graphs + "signal.yaml", "ingest.pace=realtime"});
  // Wait until the graph runs (the source reports ready last), then stop it.
  for (int i = 0; i < 300 && read_file(l.log).find("ingest ready") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(read_file(l.log).find("ingest ready") != std::string::npos);
  l.process.signal(SIGTERM);
  const auto code = l.process.wait(60);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
  CHECK(read_file(l.log).find("stopping the graph: SIGTERM") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

TEST_CASE("after a kill -9 of the launcher the next launch stops what it left running and says so") {
  auto first = start_launch("killed", {graphs + "signal.yaml", "ingest.pace=realtime"});
  for (int i = 0; i < 300 && read_file(first.log).find("ingest ready") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(read_file(first.log).find("ingest ready") != std::string::npos);
  first.process.signal(SIGKILL);
  REQUIRE(first.process.wait(10).has_value());
  CHECK(myoflow_processes_left() > 0);  // its nodes and RouDi are orphans now

  auto second = start_launch("again", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0",
                                       "ingest.pace=fast"});
  const auto code = second.process.wait(120);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, read_file(second.log));
  const std::string log = read_file(second.log);
  CHECK(log.find("removed node ingest") != std::string::npos);
  CHECK(log.find("removed roudi") != std::string::npos);
  CHECK(read_file(second.out).find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

}  // TEST_SUITE
