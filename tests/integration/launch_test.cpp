// myoflow launch: a graph file runs to its end; a failing required node stops the graph with
// its error; SIGTERM stops everything; nothing the launcher started outlives it.

#include <doctest/doctest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <thread>

#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "harness.hpp"

using namespace myoflow::runtime;

namespace {

struct Launch {
  ChildProcess process;
  std::string out, log, work;
};

Launch start_launch(const std::string& name, std::vector<std::string> args,
                    const std::vector<std::pair<std::string, std::string>>& env = {}) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("myoflow-launch-" + name)).string();
  std::filesystem::create_directories(dir);
  Launch l{{}, dir + "/launch.out", dir + "/launch.log", dir + "/work"};
  args.insert(args.begin(), {executable_dir() + "/myoflow", "launch"});
  args.insert(args.end(), {"--work-dir", l.work});
  ChildProcess::Options o;
  o.stdout_path = l.out;
  o.stderr_path = l.log;
  o.env = env;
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

// Runs a launch that must fail in its preflight: returns its log; checks that nothing started.
std::string failed_preflight(const std::string& name, std::vector<std::string> args,
                             const std::vector<std::pair<std::string, std::string>>& env = {}) {
  auto l = start_launch(name, std::move(args), env);
  const auto code = l.process.wait(60);
  REQUIRE(code.has_value());
  const std::string log = read_file(l.log);
  CHECK_MESSAGE(*code == 69, log);
  CHECK(log.find("nothing was started") != std::string::npos);
  CHECK(log.find("ready (pid") == std::string::npos);
  CHECK(myoflow_processes_left() == 0);
  return log;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto end = std::min(text.find('\n', start), text.size());
    out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

// The number after "key": in a JSON line (our own flat output), or -1.
double json_number(const std::string& line, const std::string& key) {
  const auto at = line.find("\"" + key + "\":");
  if (at == std::string::npos) return -1;
  try {
    return std::stod(line.substr(at + key.size() + 3));
  } catch (...) {
    return -1;
  }
}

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
  REQUIRE(myoflow::test::wait_for_text(l.log, "ingest ready"));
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
  REQUIRE(myoflow::test::wait_for_text(first.log, "ingest ready"));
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

TEST_CASE("with --json the live view is one JSON object per node per period, then each node's output") {
  auto l = start_launch("json", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0",
                                 "ingest.pace=realtime", "--json", "--status-every", "1"});
  const auto code = l.process.wait(120);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, read_file(l.log));
  int status = 0, running_with_rate = 0, outputs = 0;
  for (const auto& line : lines_of(read_file(l.out))) {
    INFO(line);
    REQUIRE(line.size() > 2);
    CHECK(line.front() == '{');  // stdout holds nothing but JSON objects
    CHECK(line.back() == '}');
    if (line.find("\"event\":\"status\"") != std::string::npos) {
      ++status;
      for (const char* key : {"time", "restarts", "uptime_s", "rate_hz", "messages", "dropped", "gaps", "cpu_share"})
        CHECK(json_number(line, key) >= 0);
      CHECK(line.find("\"compute_p99_us\":") != std::string::npos);
      if (line.find("\"node\":\"filter\"") != std::string::npos && line.find("\"state\":\"running\"") != std::string::npos &&
          json_number(line, "rate_hz") > 50)
        ++running_with_rate;
    }
    if (line.find("\"event\":\"output\"") != std::string::npos) ++outputs;
  }
  CHECK(status >= 8);            // 4 nodes, at least two periods
  CHECK(running_with_rate >= 1);  // the filter passes ~100 blocks/s of the realtime stream
  CHECK(outputs >= 1);           // the sink's report
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

TEST_CASE("off a terminal the live view is a plain status line per node, and --quiet prints none") {
  auto plain = start_launch("plain", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0",
                                      "ingest.pace=realtime", "--status-every", "1"});
  REQUIRE(plain.process.wait(120) == std::optional<int>(0));
  const std::string out = read_file(plain.out);
  CHECK(out.find("status ingest state=running") != std::string::npos);
  CHECK(out.find("status sink state=exited exit=0") != std::string::npos);
  CHECK(out.find(" restarts=0") != std::string::npos);
  CHECK(read_file(plain.log).find("preflight: RouDi: none running; starting one with pools sized from the graph") !=
        std::string::npos);

  auto quiet = start_launch("quiet", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0",
                                      "ingest.pace=realtime", "--status-every", "1", "--quiet"});
  REQUIRE(quiet.process.wait(120) == std::optional<int>(0));
  CHECK(read_file(quiet.out).find("status ") == std::string::npos);
  CHECK(read_file(quiet.out).find("sink:") != std::string::npos);  // the report still comes at the end
  CHECK(read_file(quiet.log).find("preflight:") == std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

TEST_CASE("preflight refuses a /dev/shm too small for the graph's pools and says what to do") {
  const std::string log = failed_preflight("shm", {graphs + "signal.yaml"}, {{"MYOFLOW_SHM_FREE_BYTES", "1000000"}});
  CHECK(log.find("/dev/shm: RouDi needs") != std::string::npos);
  CHECK(log.find("has only 1.0 MiB free (MYOFLOW_SHM_FREE_BYTES says so)") != std::string::npos);
  CHECK(log.find("--shm-size") != std::string::npos);
}

TEST_CASE("preflight refuses a DDS configuration file that cannot be read") {
  const std::string log =
      failed_preflight("dds", {graphs + "signal.yaml"}, {{"CYCLONEDDS_URI", "file:///nonexistent/cyclonedds.xml"}});
  CHECK(log.find("DDS: CYCLONEDDS_URI=file:///nonexistent/cyclonedds.xml names a file that cannot be read") !=
        std::string::npos);
}

TEST_CASE("preflight refuses a running RouDi whose pools cannot hold the graph's types") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-small-roudi").string();
  std::filesystem::create_directories(dir);
  auto roudi = Roudi::start({{128, 64}, {1024, 64}}, dir);
  unsetenv("MYOFLOW_IOX_MAX_CHUNK_BYTES");  // so the launcher reads the pools from RouDi's own config file
  auto l = start_launch("small-roudi", {graphs + "signal.yaml"});
  const auto code = l.process.wait(60);
  REQUIRE(code.has_value());
  const std::string log = read_file(l.log);
  CHECK_MESSAGE(*code == 69, log);
  CHECK(log.find("RouDi: the running RouDi (pid " + std::to_string(roudi.pid()) + ", " + dir +
                 "/roudi.toml) has no chunk large enough for topic") != std::string::npos);
  CHECK(log.find("the largest pool has 1024 B") != std::string::npos);
  roudi.stop();
}

TEST_CASE("preflight refuses settings.roudi external when no RouDi runs") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-external").string();
  std::filesystem::create_directories(dir);
  std::string text = read_file(graphs + "signal.yaml");
  text.replace(text.find("roudi: auto"), 11, "roudi: external");
  {
    std::ofstream(dir + "/external.yaml") << text;
  }
  const std::string log = failed_preflight("external", {dir + "/external.yaml"});
  CHECK(log.find("says settings.roudi: external, but no RouDi runs") != std::string::npos);
}

TEST_CASE("a stale state file and stale iceoryx files of killed processes are removed and the launch says so") {
  std::filesystem::create_directories("/tmp/myoflow-launch");
  { std::ofstream("/tmp/myoflow-launch/signal.state") << "launcher - 999999\nroudi - 999998\nnode ingest 999997\n"; }
  { std::ofstream("/tmp/myoflow_ghost_999996") << ""; }
  { std::ofstream("/tmp/iceoryx_rt_999995_12345.lock") << ""; }
  auto l = start_launch("stale", {graphs + "signal.yaml", "ingest.source=bundled:?split=test&cycles=0&gestures=0",
                                  "ingest.pace=fast"});
  REQUIRE(l.process.wait(120) == std::optional<int>(0));
  const std::string log = read_file(l.log);
  CHECK(log.find("removed the stale state file /tmp/myoflow-launch/signal.state of an earlier launch (launcher pid "
                 "999999) that did not stop cleanly") != std::string::npos);
  CHECK(log.find("removed 2 stale iceoryx socket/lock file(s)") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists("/tmp/myoflow_ghost_999996"));
  CHECK_FALSE(std::filesystem::exists("/tmp/myoflow-launch/signal.state"));
}

TEST_CASE("a second launch of a graph that is running is refused while the first runs on") {
  auto first = start_launch("first", {graphs + "signal.yaml", "ingest.pace=realtime"});
  REQUIRE(myoflow::test::wait_for_text(first.log, "ingest ready"));
  auto second = start_launch("second", {graphs + "signal.yaml"});
  const auto code = second.process.wait(60);
  REQUIRE(code.has_value());
  CHECK(*code == 69);
  CHECK(read_file(second.log).find("this graph is already running: launcher pid") != std::string::npos);
  CHECK(first.process.running());
  first.process.signal(SIGTERM);
  REQUIRE(first.process.wait(60) == std::optional<int>(0));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}


TEST_CASE("on a terminal myoflow launch redraws its live view in place, one line per node") {
  // A pseudo-terminal: the launcher's stdout is its slave side (so isatty() holds), this test reads
  // the master side, as a terminal emulator would.
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  REQUIRE(master >= 0);
  REQUIRE(grantpt(master) == 0);
  REQUIRE(unlockpt(master) == 0);
  const std::string slave = ptsname(master);
  {  // raw output: no \n -> \r\n, so the bytes read are the bytes written
    const int s = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
    REQUIRE(s >= 0);
    termios t{};
    REQUIRE(tcgetattr(s, &t) == 0);
    t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
    REQUIRE(tcsetattr(s, TCSANOW, &t) == 0);
    ::close(s);
  }
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-launch-tty").string();
  std::filesystem::create_directories(dir);
  ChildProcess::Options o;
  o.stdout_path = slave;
  o.stderr_path = dir + "/launch.log";
  auto p = ChildProcess::spawn({executable_dir() + "/myoflow", "launch", graphs + "signal.yaml",
                                "ingest.source=bundled:?split=test&cycles=0&gestures=0", "ingest.pace=realtime",
                                "--status-every", "0.5", "--work-dir", dir + "/work"},
                               o);
  std::string screen;
  std::optional<int> code;
  // Up to 120 s by the clock; drain the master so the launcher never blocks on it. poll returns at
  // once with POLLHUP while nobody holds the slave open (before the launcher has opened it), so a
  // count of polls is no clock: sleep then instead.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!code && std::chrono::steady_clock::now() < until) {
    pollfd pfd{master, POLLIN, 0};
    if (poll(&pfd, 1, 50) > 0 && (pfd.revents & POLLIN) != 0) {
      char buf[4096];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n > 0) screen.append(buf, static_cast<std::size_t>(n));
    } else if ((pfd.revents & POLLHUP) != 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    code = p.wait(0);
  }
  for (;;) {  // what is left in the pty after the launcher's exit
    pollfd pfd{master, POLLIN, 0};
    char buf[4096];
    ssize_t n = 0;
    if (poll(&pfd, 1, 100) <= 0 || (n = ::read(master, buf, sizeof buf)) <= 0) break;
    screen.append(buf, static_cast<std::size_t>(n));
  }
  ::close(master);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, read_file(dir + "/launch.log"));
  INFO(screen);
  // No plain status lines on a terminal: the table instead, with its header and a line per node.
  CHECK(screen.find("status ingest state=") == std::string::npos);
  const std::string header = "\x1b[2Knode ";
  CHECK(screen.find(header) != std::string::npos);
  for (const char* node : {"ingest", "filter", "features", "sink"})
    CHECK_MESSAGE(screen.find(std::string("\x1b[2K") + node + " ") != std::string::npos, node);
  // Redrawn in place: after the first draw, the cursor goes back up to the table's first line
  // (CSI <n> F, n = header + 4 nodes) before each redraw, and each line is erased (CSI 2 K) first.
  const std::string up = "\x1b[5F";
  std::size_t redraws = 0;
  for (auto at = screen.find(up); at != std::string::npos; at = screen.find(up, at + 1)) {
    ++redraws;
    CHECK(screen.compare(at + up.size(), header.size(), header) == 0);  // straight into the header, redrawn
  }
  CHECK(redraws >= 2);
  // The last table shows every node ended, each with its exit code.
  const auto last = screen.rfind(header);
  REQUIRE(last != std::string::npos);
  const std::string final_table = screen.substr(last);
  for (const char* node : {"ingest", "filter", "features", "sink"})
    CHECK(std::regex_search(final_table, std::regex(std::string("\x1b\\[2K") + node + " +exited 0 ")));
  // Running rows showed a rate: the filter passes ~100 blocks/s of the realtime stream.
  CHECK(std::regex_search(screen, std::regex("\x1b\\[2Kfilter +running +[0-9]+ +[0-9]+\\.[0-9]")));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(myoflow_processes_left() == 0);
}

}  // TEST_SUITE
