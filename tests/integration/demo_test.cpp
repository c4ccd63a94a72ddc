// The README's main job, end to end: `myoflow demo` calibrates, starts RouDi and the
// self-calibration graph, the stream ends by itself, a model adapted live is swapped in, and the
// summary compares served and static predictions and covers every stage and hop.

#include <doctest/doctest.h>

#include <filesystem>
#include <regex>
#include <set>

#include "myoflow/runtime/process.hpp"

using namespace myoflow::runtime;

TEST_SUITE("integration.demo") {

TEST_CASE("myoflow demo calibrates, streams the bundled test block with a live model swap and reports accuracy and every hop") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-demo-test").string();
  std::filesystem::create_directories(dir);
  for (const std::string transport : {"iox", "dds"}) {
    INFO("transport " << transport);
    ChildProcess::Options o;
    o.stdout_path = dir + "/demo-" + transport + ".out";
    o.stderr_path = dir + "/demo-" + transport + ".log";
    // A minute of data (cycle 0 of the test block), an adaptation every 20 s of it: two swaps.
    auto demo = ChildProcess::spawn({executable_dir() + "/myoflow", "demo", "--train-source", "bundled:?split=train&cycles=0,1",
                                     "--source", "bundled:?split=test&cycles=0", "--policy", "every:20", "--epochs", "2",
                                     "--pace", "x10", "--transport", transport, "--work-dir", dir + "/" + transport},
                                    o);
    const auto code = demo.wait(280);
    REQUIRE_MESSAGE(code.has_value(), read_file(o.stderr_path));
    CHECK_MESSAGE(*code == 0, read_file(o.stderr_path));
    const std::string out = read_file(o.stdout_path);
    INFO(out);
    CHECK(out.find("sink: ") != std::string::npos);
    CHECK(out.find("; 0 gaps, 0 out of order, 0 refused\n") != std::string::npos);
    CHECK(out.find("compute  ingest") != std::string::npos);
    CHECK(out.find("hop      ingest -> filter") != std::string::npos);
    CHECK(out.find("hop      filter -> features") != std::string::npos);
    CHECK(out.find("hop      features -> infer") != std::string::npos);
    CHECK(out.find("hop      infer -> sink") != std::string::npos);
    CHECK(out.find("accuracy ") != std::string::npos);
    CHECK(out.find("end to end") != std::string::npos);
    CHECK(out.find("sink_static: ") != std::string::npos);
    CHECK(out.find("hop      features -> infer_static") != std::string::npos);
    // Both branches saw every window, and adapted models were published while the stream ran
    // (which windows they serve depends on the machine's load: the live swap itself is held by
    // the self-calibration integration test).
    CHECK(out.find("; 0 gaps, 0 out of order, 0 refused\n", out.find("sink_static: ")) != std::string::npos);
    CHECK(out.find(" windows: v2 published after") != std::string::npos);
    CHECK(out.find("served model against the start model") != std::string::npos);
    CHECK(out.find("\n  v1 (start) ") != std::string::npos);
    CHECK(out.find("\n  all ") != std::string::npos);
    CHECK(out.find("without a static twin") == std::string::npos);
  }
}

TEST_CASE("myoflow demo --cross-day calibrates on the bundled Kanoga day 1 and adapts across days 2 and 3") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-demo-cross-day").string();
  ChildProcess::Options o;
  o.stdout_path = dir + ".out";
  o.stderr_path = dir + ".log";
  auto demo = ChildProcess::spawn({executable_dir() + "/myoflow", "demo", "--cross-day", "--epochs", "5", "--work-dir", dir}, o);
  const auto code = demo.wait(280);
  REQUIRE_MESSAGE(code.has_value(), read_file(o.stderr_path));
  CHECK_MESSAGE(*code == 0, read_file(o.stderr_path));
  const std::string out = read_file(o.stdout_path);
  INFO(out);
  // Both days reached both branches whole (32 segments of 28 windows a day), no filter stage.
  CHECK(out.find("sink: 1793 messages") != std::string::npos);
  CHECK(out.find("sink_static: 1793 messages") != std::string::npos);
  CHECK(out.find("hop      ingest -> features") != std::string::npos);
  CHECK(out.find("session 2: 896 windows") != std::string::npos);
  CHECK(out.find("session 3: 896 windows") != std::string::npos);
  // Each day is a new donning: the calibration model serves it again (day 3), a first response
  // (its batch-norm statistics from the day's first gesture: one median hold of the calibration
  // day, whose trials are 28 windows each) is published within seconds of its data,
  // then an adaptation of the calibration model on the day so far (after 10 s: 200 windows), all while
  // the day streams.
  CHECK(out.find("session 3: new session: the calibration model serves again as v") != std::string::npos);
  for (const std::string day : {"2", "3"}) {
    INFO("session " << day);
    CHECK(out.find("session " + day + ": first response on 28 windows: v") != std::string::npos);
    CHECK(std::regex_search(out, std::regex("session " + day + ": every on 2\\d\\d windows: v")));  // at 10 s, 200 windows or a few more
    CHECK(std::regex_search(out, std::regex("session " + day + ": first response on 28 windows: v\\d+ published")));
  }
  // Day 2 follows the calibration day, so no model adapted on a donning comes before it. Day 3's
  // first responses also try day 2's adapted model when one served it (previous_model=evidence),
  // and say which of the two serves.
  CHECK(out.find("session 2: first response on 28 windows: the last session's model") == std::string::npos);
  if (std::regex_search(out, std::regex(R"(session 2: every on \d+ windows: v\d+ published)")))
    CHECK(std::regex_search(
        out, std::regex("session 3: first response on 28 windows: the last session's model (serves|does not serve) over 28 windows")));
  // Versions served on day 3 are day 3's own: the row of the model adapted on day 2, if any,
  // holds only the windows that went by before the calibration model arrived.
  const std::regex day3_rows(R"(\n  session 3 v(\d+)\s+(\d+)\s)");
  std::size_t day3 = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), day3_rows); it != std::sregex_iterator(); ++it)
    day3 += std::stoul((*it)[2]);
  CHECK(day3 == 896);
  CHECK(out.find("\n  session 2 v1 (start) ") != std::string::npos);
  CHECK(out.find("\n  session 3 ") != std::string::npos);
  CHECK(out.find("without a static twin") == std::string::npos);
}

}  // TEST_SUITE

TEST_CASE("myoflow eval kanoga-live --quick runs the live loop through the bundled days and scores it beside the offline protocol") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-eval-live").string();
  std::filesystem::remove_all(dir);
  ChildProcess::Options o;
  o.stdout_path = dir + ".out";
  o.stderr_path = dir + ".log";
  auto eval = ChildProcess::spawn({executable_dir() + "/myoflow", "eval", "kanoga-live", "--data", "bundled", "--quick",
                                   "--out", dir},
                                  o);
  const auto code = eval.wait(280);
  REQUIRE_MESSAGE(code.has_value(), read_file(o.stderr_path));
  CHECK_MESSAGE(*code == 0, read_file(o.stderr_path));
  const std::string out = read_file(o.stdout_path);
  INFO(out);
  CHECK(std::filesystem::exists(dir + "/kanoga-live.md"));
  CHECK(std::filesystem::exists(dir + "/kanoga-live.csv"));
  // Both bundled days, every window of each scored on both branches.
  const std::regex day(R"(\| subject 1 day (\d) \| ([0-9.]+) \| ([0-9.]+) \| ([-+][0-9.]+) \|[^\n]*\| (\d+) \|\n)");
  std::size_t days = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), day); it != std::sregex_iterator(); ++it) {
    ++days;
    CHECK((*it)[5] == "896");
  }
  CHECK(days == 2);
  // The loop's purpose: over the two re-donnings the served model beats the day-1 model left alone.
  std::smatch m;
  REQUIRE(std::regex_search(out, m, std::regex(R"(\| served mean - static mean \| ([-+][0-9.]+) \|)")));
  CHECK(std::stod(m[1]) > 0);
  // Where in a day it gains: served - static per 5 s, 896 windows of 50 ms making nine bins of
  // both days.
  CHECK(std::regex_search(out, std::regex(R"(\| served - static \|( [-+]\d+\.\d \|){9}\n)")));
  CHECK(std::regex_search(out, std::regex(R"(\| days \|( 2 \|){9}\n)")));
  // Each candidate is listed with what the guard measured on the session, so that another rule
  // can be scored on the same run.
  const std::string csv = read_file(dir + "/kanoga-live.csv");
  CHECK(std::regex_search(csv, std::regex(R"(every candidate,subject 1 day \d v\d+(-\d+)?,candidate prior_distance,0\.\d{6}\n)")));
  CHECK(std::regex_search(csv, std::regex(R"(every candidate,subject 1 day \d v\d+(-\d+)?,prior_floor,0\.\d{6}\n)")));
  CHECK(std::regex_search(csv, std::regex(R"(every candidate,subject 1 day \d v\d+(-\d+)?,true change \(points\),[-+]\d+\.\d\d\n)")));
  // Which model a first response started from (previous_model=evidence tries two).
  CHECK(std::regex_search(csv, std::regex(R"(every candidate,subject 1 day \d v\d+(-\d+)?,first response from,(calibration|previous v\d+|–)\n)")));
  // One row per candidate: a rejected candidate keeps the version the next one gets.
  std::set<std::string> names;
  std::size_t candidates = 0;
  const std::regex kind_row(R"(every candidate,([^,]+),kind,)");
  for (auto it = std::sregex_iterator(csv.begin(), csv.end(), kind_row); it != std::sregex_iterator(); ++it, ++candidates)
    names.insert((*it)[1]);
  CHECK(candidates > 0);
  CHECK(names.size() == candidates);
}
