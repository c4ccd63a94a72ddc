#pragma once
// What the fault tests share, on top of tests/integration/harness.hpp: a launch of a graph file
// written by the test, waiting on its launcher's log, the processes of this test's PID namespace (each test
// case runs in its own: isolate.sh), their resident memory.

#include <doctest/doctest.h>

#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../integration/harness.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::test {

namespace fs = std::filesystem;

/// A fresh folder for a test case under this namespace's private /tmp.
inline std::string fresh_dir(const std::string& name) {
  const std::string dir = (fs::temp_directory_path() / name).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// The first group of `pattern` in text; fails the test if there is none.
inline std::string match(const std::string& text, const std::string& pattern) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(text, m, std::regex(pattern)), "no '" << pattern << "' in:\n" << text);
  return m[1];
}

/// Live (not zombie) processes of this PID namespace whose name starts with `prefix`: (pid, name).
inline std::vector<std::pair<pid_t, std::string>> processes(const std::string& prefix) {
  std::vector<std::pair<pid_t, std::string>> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || std::stoi(pid) == getpid()) continue;
    std::string comm, stat;
    try {
      comm = runtime::read_file(e.path().string() + "/comm");
      stat = runtime::read_file(e.path().string() + "/stat");
    } catch (...) {
      continue;
    }
    if (!comm.empty() && comm.back() == '\n') comm.pop_back();
    const auto close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size() && stat[close + 2] == 'Z') continue;
    if (comm.rfind(prefix, 0) == 0) out.emplace_back(static_cast<pid_t>(std::stol(pid)), comm);
  }
  return out;
}

/// The pid of the one running process called `comm` (names are cut to 15 characters), or -1.
inline pid_t pid_of(const std::string& comm) {
  for (const auto& [pid, name] : processes(comm.substr(0, 15)))
    if (name == comm.substr(0, 15)) return pid;
  return -1;
}

/// Resident memory of pid in KiB (VmRSS of /proc/<pid>/status), or -1 if it is gone.
inline long rss_kib(pid_t pid) {
  try {
    const std::string s = runtime::read_file("/proc/" + std::to_string(pid) + "/status");
    const auto at = s.find("VmRSS:");
    if (at == std::string::npos) return -1;
    return std::stol(s.substr(at + 6));
  } catch (...) {
    return -1;
  }
}

/// myoflow launch of a graph file, its stdout and stderr in dir/launch.{out,log}, nodes' logs in dir/work.
struct Launch {
  std::string dir, out, log, work;
  runtime::ChildProcess process;

  Launch(const std::string& dir_, const std::string& graph_file, std::vector<std::string> args) : dir(dir_) {
    fs::create_directories(dir);
    out = dir + "/launch.out";
    log = dir + "/launch.log";
    work = dir + "/work";
    args.insert(args.begin(), {bin("myoflow"), "launch", graph_file});
    args.insert(args.end(), {"--work-dir", work});
    runtime::ChildProcess::Options o;
    o.stdout_path = out;
    o.stderr_path = log;
    process = runtime::ChildProcess::spawn(args, o);
  }
  std::string node_log(const std::string& node) const { return text_of(work + "/" + node + ".log"); }
  /// What a launch that did not end leaves to read before its namespace goes: the launcher's
  /// log, the last lines of every node's log, and which processes still run.
  std::string state() const {
    std::string text = "launcher log:\n";
    text.append(text_of(log));
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(work, ec)) {
      if (e.path().extension() != ".log") continue;
      const std::string t = text_of(e.path().string());
      std::size_t at = t.size();  // back over its last dozen lines
      for (int lines = 0; lines < 12 && at != 0; ++lines) {
        const std::size_t newline = t.rfind('\n', at - 1);
        at = newline == std::string::npos ? 0 : newline;
      }
      // Appended piece by piece: GCC 12 misreads a chain of + here as an overlapping copy.
      text.append("\n").append(e.path().filename().string()).append(" (last lines):\n").append(t, at);
    }
    // With --status-every, each node's last counters say which one stopped taking messages.
    std::map<std::string, std::string> status;
    std::istringstream view(text_of(out));
    for (std::string line; std::getline(view, line);)
      if (line.rfind("status ", 0) == 0) status[line.substr(7, line.find(' ', 7) - 7)] = line;
    if (!status.empty()) text += "\nlast status lines:";
    for (const auto& [node, line] : status) text.append("\n").append(line);
    text += "\nstill running:";
    for (const auto& [pid, name] : processes(""))
      text.append(" ").append(name).append("(").append(std::to_string(pid)).append(")");
    return text;
  }
  std::string node_out(const std::string& node) const { return text_of(work + "/" + node + ".out"); }
  /// Waits until the launcher logged "<node> ready" `times` times (the first start is 1).
  bool wait_ready(const std::string& node, std::size_t times = 1, double timeout_s = 60) {
    const std::int64_t deadline = runtime::now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (count_of(text_of(log), node + " ready (pid") < times) {
      if (runtime::now_ns() > deadline || !process.running()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
};

/// The last report in a sink's stdout (a node started again may append to its files).
inline std::string last_report(const std::string& out) {
  const auto at = out.rfind("sink: ");
  return at == std::string::npos ? out : out.substr(at);
}

/// After the launcher started the graph again (a new RouDi and every node): the second run's
/// stream reached the sink to its end with nothing lost, and nothing of the graph still runs.
inline void check_second_run_complete(const Launch& l) {
  const std::string report = last_report(l.node_out("sink"));
  CHECK(report.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  CHECK(report.find("stopped before end of stream") == std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  CHECK(processes("myoflow").empty());
  CHECK(processes("iox-roudi").empty());
}

/// What a node logged after `before` (the log at some moment): whether the launcher truncates
/// or appends the log of a node it starts again.
inline std::string logged_since(const std::string& log, const std::string& before) {
  return log.compare(0, before.size(), before) == 0 ? log.substr(before.size()) : log;
}

/// Writes a graph file into dir and returns its path.
inline std::string write_graph(const std::string& dir, const std::string& name, const std::string& yaml) {
  const std::string path = dir + "/" + name + ".yaml";
  std::ofstream(path) << yaml;
  return path;
}

/// An LDA on TSD features of the bundled train block (what `myoflow demo` calibrates with), in dir/lda.myom.
inline std::string fit_lda(const std::string& dir) {
  run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train", "--features", "tsd", "--out", dir + "/train"});
  run_tool(dir, "fit-lda", {"model", "fit-lda", "--features", dir + "/train/tsd.npy", "--labels",
                            dir + "/train/labels.npy", "--feature-set", "tsd", "--out", dir + "/lda.myom"});
  return dir + "/lda.myom";
}

}  // namespace myoflow::test
