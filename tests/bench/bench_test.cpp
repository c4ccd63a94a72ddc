// The `myoflow bench` commands in their short modes, as CI runs them (docs/benchmarks.md): each
// writes its results folder (CSV, Markdown with the command and the machine, SVG, machine.txt),
// and what it reports is what was measured. Timing is never asserted: only that every case ran,
// its numbers are present and sane, and the files agree with each other. `bench latency` has its
// own test in tests/integration (its sums are checked there, message by message).

#include <doctest/doctest.h>

#include <cmath>

#include <filesystem>
#include <map>
#include <regex>

#include "../integration/harness.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

using Row = test::CsvRow;
using test::read_csv_rows;

std::string scratch(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

void check_folder(const std::string& out, const char* svg, const std::string& command) {
  for (const char* f : {"results.csv", "results.md", "machine.txt", svg})
    CHECK_MESSAGE(std::filesystem::exists(out + "/" + f), f);
  const std::string md = read_file(out + "/results.md");
  CHECK(md.find("Command: `" + test::bin("myoflow") + " " + command) != std::string::npos);
  CHECK(read_file(out + "/machine.txt").find("## lscpu") != std::string::npos);
  const std::string s = read_file(out + "/" + svg);
  CHECK(s.rfind("<svg", 0) == 0);
  CHECK(s.find("</svg>") != std::string::npos);
}

}  // namespace

TEST_CASE("bench transport measures iox, dds over shared memory and dds over UDP for every payload, beside the raw APIs, in rounds, losing nothing") {
  const std::string dir = scratch("bench-transport"), out = dir + "/results";
  test::run_tool(dir, "bench", {"bench", "transport", "--count", "60", "--warmup", "10", "--rounds", "2", "--out", out});
  check_folder(out, "latency.svg", "bench transport");
  const auto rows = read_csv_rows(out + "/results.csv");
  REQUIRE(rows.size() == 30);
  std::map<std::string, std::size_t> per_path;
  std::map<std::string, std::size_t> per_round;
  for (const auto& r : rows) {
    CAPTURE(r.at("path"));
    CAPTURE(r.at("size"));
    ++per_path[r.at("path")];
    ++per_round[r.at("round")];
    CHECK(r.at("received") == "60");
    CHECK(r.at("lost") == "0");
    // The order of the quantiles holds by construction (runtime/quantile.hpp, unit-tested). What
    // can go wrong here is the measurement: a one-way trip is part of its round trip (both on
    // this machine's one clock), so its median cannot exceed the round trip's.
    const double p50 = std::stod(r.at("one_way_p50_us")), rtt50 = std::stod(r.at("rtt_p50_us"));
    CHECK(p50 > 0);
    CHECK(p50 <= rtt50);
    // Shared memory and loans where the path promises them, and only there.
    const bool shm = r.at("path") != "dds-udp";  // the raw peers too: iox-raw, dds-shm-raw
    CHECK(r.at("shm") == (shm ? "1" : "0"));
    CHECK(r.at("loan") == (shm ? "1" : "0"));
  }
  CHECK(per_path == std::map<std::string, std::size_t>{
                        {"dds-shm", 6}, {"dds-shm-raw", 6}, {"dds-udp", 6}, {"iox", 6}, {"iox-raw", 6}});
  CHECK(per_round == std::map<std::string, std::size_t>{{"1", 15}, {"2", 15}});
  // Zero copy: iceoryx sent no datagram at all; the UDP path sent at least one per 1 MiB message.
  for (const auto& r : rows) {
    if (r.at("path") == "iox" || r.at("path") == "iox-raw") CHECK(r.at("udp_datagrams") == "0");
    if (r.at("path") == "dds-udp" && r.at("size") == "1m") CHECK(std::stoul(r.at("udp_datagrams")) >= 70);
  }
  CHECK(read_file(out + "/results.md").find("Growth of the median") != std::string::npos);
  CHECK(read_file(out + "/results.md").find("myoflow over the raw API") != std::string::npos);
  // Each round's ratio, and per path and payload their median over the rounds.
  const std::string md = read_file(out + "/results.md");
  CHECK(std::regex_search(md, std::regex(R"(\| iox \| 2k \| 2 \| [0-9.]+ \| [0-9.]+ \| [0-9.]+ \|)")));
  CHECK(std::regex_search(md, std::regex(R"(\| dds-shm \| 1m \| \*\*[0-9.]+\*\* \([0-9.]+–[0-9.]+\) \|)")));
}

TEST_CASE("bench compute --quick times the filter, the windower and every registered feature set") {
  const std::string dir = scratch("bench-compute"), out = dir + "/results";
  test::run_tool(dir, "bench", {"bench", "compute", "--quick", "--out", out});
  check_folder(out, "compute.svg", "bench compute --quick");
  const auto rows = read_csv_rows(out + "/results.csv");
  // Every feature set the registry lists is there, by name (`myoflow features list`).
  const std::string listed = test::run_tool(dir, "list", {"features", "list"});
  std::size_t sets = 0;
  for (const auto& r : rows) {
    CAPTURE(r.at("benchmark"));
    CHECK(std::stod(r.at("ns_per_call")) > 0);
    CHECK(std::stod(r.at("iterations")) >= 1);
    if (r.at("benchmark").rfind("BM_feature/", 0) == 0) {
      ++sets;
      CHECK(listed.find(r.at("benchmark").substr(11)) != std::string::npos);
    }
  }
  CHECK(sets >= 30);
  for (const char* b : {"BM_filter_streaming/10", "BM_filter_streaming/50", "BM_windower", "BM_feature/tsd"}) {
    bool found = false;
    for (const auto& r : rows) found = found || r.at("benchmark") == b;
    CHECK_MESSAGE(found, b);
  }
  CHECK(read_file(out + "/results.md").find("| BM_feature/spectrogram |") != std::string::npos);
}

TEST_CASE("bench inference --quick times the ConvNet, the TSD DNN and the LDA per window and the batched TSD DNN") {
  const std::string dir = scratch("bench-inference"), out = dir + "/results";
  test::run_tool(dir, "bench", {"bench", "inference", "--quick", "--out", out});
  check_folder(out, "inference.svg", "bench inference --quick");
  const auto rows = read_csv_rows(out + "/results.csv");
  std::map<std::string, Row> by;
  for (const auto& r : rows) by[r.at("model") + "/" + r.at("batch")] = r;
  for (const char* k : {"convnet/1", "tsd_dnn/1", "lda_tsd/1"}) {
    REQUIRE_MESSAGE(by.count(k), k);
    const auto& r = by[k];
    CHECK(r.at("impl") == "myoflow");
    CHECK(r.at("count") == "300");
    CHECK(std::stod(r.at("p50_us")) > 0);
    CHECK(std::isfinite(std::stod(r.at("max_us"))));
  }
  REQUIRE(by.count("tsd_dnn/256"));
  CHECK(std::stod(by["tsd_dnn/256"].at("windows_per_s")) > 0);
  CHECK(rows.size() == 4);  // --quick leaves PyTorch out
}

TEST_CASE("bench adapt --quick runs one SCADANN adaptation on the bundled recording and times its three steps") {
  const std::string dir = scratch("bench-adapt"), out = dir + "/results";
  const std::string printed =
      test::run_tool(dir, "bench", {"bench", "adapt", "--quick", "--out", out, "--work-dir", dir + "/work"});
  check_folder(out, "adapt.svg", "bench adapt --quick");
  const auto rows = read_csv_rows(out + "/results.csv");
  REQUIRE(rows.size() == 1);
  const auto& r = rows[0];
  CHECK(r.at("arch") == "tsd-dnn");
  CHECK(r.at("impl") == "myoflow");
  const double dann = std::stod(r.at("dann_s")), relabel = std::stod(r.at("relabel_s")),
               step3 = std::stod(r.at("step3_s")), total = std::stod(r.at("total_s"));
  CHECK(dann > 0);
  CHECK(step3 > 0);
  CHECK(total == doctest::Approx(dann + relabel + step3).epsilon(0.01));
  // The heuristic kept some of the target's windows, and no more than it has (the second extract
  // printed is the target's: "... -> N windows ...").
  const auto arrow = printed.find("-> ", printed.find("-> ") + 1);
  REQUIRE(arrow != std::string::npos);
  const std::size_t windows = std::stoul(printed.substr(arrow + 3));
  CHECK(windows > 100);
  CHECK(std::stoul(r.at("kept")) > 0);
  CHECK(std::stoul(r.at("kept")) <= windows);
}
