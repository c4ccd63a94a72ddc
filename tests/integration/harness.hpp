#pragma once
// What the graph-level integration tests share: run a myoflow command, wait for a line in a log,
// and a graph of stage processes under a RouDi of its own (each test case runs in private
// namespaces: isolate.sh).

#include <doctest/doctest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"

namespace myoflow::test {

/// One line of a results CSV the tools write, by column name.
using CsvRow = std::map<std::string, std::string>;

/// A CSV the tools write (runtime/csv.hpp), each row by column name.
inline std::vector<CsvRow> read_csv_rows(const std::string& path) {
  const runtime::CsvTable t = runtime::read_csv(path);
  std::vector<CsvRow> rows;
  for (const auto& f : t.rows) {
    CsvRow row;
    for (std::size_t i = 0; i < t.columns.size(); ++i) row[t.columns[i]] = f[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

/// The text of a file, or "" while it does not exist yet.
inline std::string text_of(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec) ? runtime::read_file(path) : std::string();
}

/// Waits up to timeout_s until `path` (a process's log) holds `what`; true if it does.
inline bool wait_for_text(const std::string& path, std::string_view what, double timeout_s = 15) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (text_of(path).find(what) == std::string::npos) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

inline std::string bin(const std::string& name) { return runtime::executable_dir() + "/" + name; }

/// Runs `myoflow <args>` with its output in dir/<name>.{out,log}; requires exit 0; returns stdout.
inline std::string run_tool(const std::string& dir, const std::string& name, const std::vector<std::string>& args) {
  runtime::ChildProcess::Options o;
  o.stdout_path = dir + "/" + name + ".out";
  o.stderr_path = dir + "/" + name + ".log";
  std::vector<std::string> argv = {bin("myoflow")};
  argv.insert(argv.end(), args.begin(), args.end());
  auto p = runtime::ChildProcess::spawn(argv, o);
  const auto code = p.wait(300);
  REQUIRE(code.has_value());
  REQUIRE_MESSAGE(*code == 0, runtime::read_file(o.stderr_path));
  return runtime::read_file(o.stdout_path);
}

/// Stage processes started by hand, each with dir/<name>.{out,log}, under a RouDi of its own.
struct Graph {
  std::string dir;
  runtime::Roudi roudi;
  std::vector<std::pair<std::string, runtime::ChildProcess>> stages;

  explicit Graph(const std::string& name, const std::vector<runtime::Mempool>& pools = runtime::default_mempools()) {
    dir = (std::filesystem::temp_directory_path() / name).string();
    std::filesystem::create_directories(dir);
    roudi = runtime::Roudi::start(pools, dir);
  }
  /// Starts argv with name=<name> and waits until it reports ready.
  void start(const std::string& name, std::vector<std::string> argv) {
    runtime::ChildProcess::Options o;
    o.stdout_path = dir + "/" + name + ".out";
    o.stderr_path = dir + "/" + name + ".log";
    o.ready_pipe = true;
    argv.push_back("name=" + name);
    stages.emplace_back(name, runtime::ChildProcess::spawn(argv, o));
    REQUIRE_MESSAGE(stages.back().second.wait_ready(30), runtime::read_file(o.stderr_path));
  }
  /// Waits for every stage to exit cleanly (the sink ends at end of stream, the others forward
  /// it and exit); returns what the node called "sink" printed, if there is one.
  std::string finish(double timeout_s = 120) {
    for (auto& stage : stages) {
      // Not a structured binding: clang 14 cannot capture one in CHECK_MESSAGE's lambda.
      const std::string& name = stage.first;
      const auto code = stage.second.wait(timeout_s);
      CHECK_MESSAGE(code.has_value(), name << " did not end; logs in " << dir);
      if (code) CHECK_MESSAGE(*code == 0, name << " failed: " << runtime::read_file(dir + "/" + name + ".log"));
    }
    const std::string sink = dir + "/sink.out";
    return std::filesystem::exists(sink) ? runtime::read_file(sink) : std::string();
  }
};

}  // namespace myoflow::test
