// The README's main job, end to end: `myoflow demo` calibrates, starts RouDi and the
// self-calibration graph, the stream ends by itself, a model adapted live is swapped in, and the
// summary compares served and static predictions and covers every stage and hop.

#include <doctest/doctest.h>

#include <filesystem>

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
  // One adaptation at the end of each day; the first is published while day 3 streams (it is
  // swapped in if it arrives before the day ends, which depends on the machine's load).
  CHECK(out.find("adapt: 2 adaptations (2 published") != std::string::npos);
  CHECK(out.find("end of session on 896 windows: v2 published") != std::string::npos);
  CHECK(out.find("\n  session 2 v1 (start) ") != std::string::npos);
  CHECK(out.find("\n  session 3 ") != std::string::npos);
  CHECK(out.find("without a static twin") == std::string::npos);
}

}  // TEST_SUITE
