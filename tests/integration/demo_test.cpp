// The README's main job, end to end: `myoflow demo` starts RouDi and three stage processes,
// the stream ends by itself, and the sink's report covers every stage and hop.

#include <doctest/doctest.h>

#include <filesystem>

#include "myoflow/runtime/process.hpp"

using namespace myoflow::runtime;

TEST_SUITE("integration.demo") {

TEST_CASE("myoflow demo calibrates, runs two bundled recordings to their end and reports accuracy and every hop") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-demo-test").string();
  std::filesystem::create_directories(dir);
  for (const std::string transport : {"iox", "dds"}) {
    INFO("transport " << transport);
    ChildProcess::Options o;
    o.stdout_path = dir + "/demo-" + transport + ".out";
    o.stderr_path = dir + "/demo-" + transport + ".log";
    auto demo = ChildProcess::spawn({executable_dir() + "/myoflow", "demo", "--train-source", "bundled:?split=train&cycles=0,1",
                                     "--source", "bundled:?split=test&cycles=0&gestures=0-1",
                                     "--pace", "x10", "--transport", transport, "--work-dir", dir + "/" + transport},
                                    o);
    const auto code = demo.wait(120);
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
  }
}

}  // TEST_SUITE
