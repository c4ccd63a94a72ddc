// `myoflow bench latency` on the bundled recording, short: the classify graph of
// pipeline/graphs/latency.yaml over two gestures (10 s of signal) at 5x real time, normal and
// under --stress, then a --duration cut. Checks the files it writes, that every message's stages
// and hops add up to its end-to-end time exactly (recomputed here from the raw records with the
// runtime's own trace arithmetic), and that every window reached the sink.

#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>

#include "harness.hpp"
#include "myoflow/runtime/trace.hpp"
#include "myoflow/sink/trace_records.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

const std::string two_gestures = "bundled:?split=test&cycles=0&gestures=0,1";

// For every record with a payload: the runtime's compute_ns and hop_ns (what the sink's live table
// uses) over the rebuilt header sum to arrival minus the first stage's input stamp, exactly.
std::size_t check_sums(const std::vector<sink::TraceRecord>& records, std::uint32_t expected_depth) {
  std::size_t checked = 0;
  for (const auto& r : records) {
    if (!r.payload) continue;
    msg::Header h{};
    h.n_trace = r.n_trace;
    for (std::uint32_t i = 0; i < r.n_trace; ++i) {
      h.trace[i].stage_id = r.trace[i].stage_id;
      h.trace[i].t_in_ns = r.trace[i].t_in_ns;
      h.trace[i].t_out_ns = r.trace[i].t_out_ns;
    }
    REQUIRE(h.n_trace == expected_depth);
    std::int64_t sum = 0;
    for (std::uint32_t i = 0; i < h.n_trace; ++i) {
      const auto c = compute_ns(h, i), hop = hop_ns(h, i, r.t_arrival_ns);
      REQUIRE(c >= 0);
      REQUIRE(hop >= 0);
      sum += c + hop;
    }
    CHECK(sum == r.t_arrival_ns - h.trace[0].t_in_ns);
    ++checked;
  }
  return checked;
}

}  // namespace

TEST_CASE("bench latency runs the classify graph normal and under stress, and every message's stages and hops add up") {
  const std::string dir = (std::filesystem::temp_directory_path() / "bench-latency").string();
  std::filesystem::create_directories(dir);
  // An LDA calibrated on the train block's first cycle, as the graph file's comment says.
  test::run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train&cycles=0", "--features", "tsd", "--out", dir + "/train"});
  test::run_tool(dir, "fit", {"model", "fit-lda", "--features", dir + "/train/tsd.npy", "--labels", dir + "/train/labels.npy",
                              "--feature-set", "tsd", "--out", dir + "/lda.myom"});
  // The windows the stream holds, counted offline by the same libraries.
  test::run_tool(dir, "expected", {"extract", "--source", two_gestures, "--features", "tsd", "--out", dir + "/expected"});
  const std::string extract_out = read_file(dir + "/expected.out");
  const auto arrow = extract_out.find("-> ");
  REQUIRE(arrow != std::string::npos);
  const std::size_t windows = std::stoul(extract_out.substr(arrow + 3));
  REQUIRE(windows > 100);

  const std::string graph = std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/latency.yaml";
  const std::string out = dir + "/results";
  const std::string printed = test::run_tool(
      dir, "bench", {"bench", "latency", graph, "infer.model_file=" + dir + "/lda.myom", "ingest.source=" + two_gestures,
                     "--rate", "5", "--stress", "--out", out, "--work-dir", dir + "/work"});
  for (const char* f : {"results.csv", "results.md", "cdf.svg", "machine.txt", "runs.csv", "cpu.csv", "delay.csv",
                        "normal/records.csv", "normal/stages.csv", "stress/records.csv", "stress/stages.csv"})
    CHECK_MESSAGE(std::filesystem::exists(out + "/" + f), f);

  for (const char* run : {"normal", "stress"}) {
    CAPTURE(run);
    const auto records = sink::read_records_csv(out + "/" + run + "/records.csv");
    // ingest, filter, features, infer each stamp the trace; the sink takes.
    CHECK(check_sums(records, 4) == windows);
    std::size_t markers = 0;
    for (const auto& r : records) markers += r.payload ? 0 : 1;
    CHECK(markers == 1);
  }
  const auto runs = test::read_csv_rows(out + "/runs.csv");
  REQUIRE(runs.size() == 2);
  for (const auto& r : runs) {
    CAPTURE(r.at("run"));
    CHECK(std::stoul(r.at("messages")) == windows);
    CHECK(std::stoul(r.at("received")) == windows + 1);            // and the end-of-stream marker
    CHECK(std::stoul(r.at("published_upstream")) == windows + 1);  // infer's final count
    CHECK(r.at("lost") == "0");
    CHECK(r.at("sum_mismatches") == "0");
    CHECK(r.at("max_abs_residual_ns") == "0");
  }
  // CPU per stage: each of the five processes, in each run, from its own last StageStats.
  const auto cpu = test::read_csv_rows(out + "/cpu.csv");
  CHECK(cpu.size() == 2 * 5);
  for (const auto& c : cpu) {
    CAPTURE(c.at("node"));
    CHECK(std::stod(c.at("cpu_s")) > 0);
    CHECK(std::stod(c.at("cpu_share")) > 0);
    CHECK(std::stod(c.at("cpu_share")) <= static_cast<double>(sysconf(_SC_NPROCESSORS_ONLN)));  // not above the machine
    CHECK(std::stod(c.at("uptime_s")) > 0);
  }
  // A line per series per run: 4 compute, 4 hops, end to end.
  const auto results = test::read_csv_rows(out + "/results.csv");
  CHECK(results.size() == 2 * 9);
  std::size_t hops = 0;
  for (const auto& r : results) {
    CHECK(std::stoul(r.at("count")) == windows);
    hops += r.at("kind") == "hop" ? 1 : 0;
  }
  CHECK(hops == 8);
  const std::string md = read_file(out + "/results.md");
  CHECK(md.find("| hop | infer -> sink |") != std::string::npos);
  CHECK(md.find("Percentiles do not add up") != std::string::npos);
  CHECK(md.find("## CPU per stage") != std::string::npos);
  CHECK(md.find("| features | half window | 75.00 |") != std::string::npos);
  CHECK(md.find("myoflow adapt --method scadann") != std::string::npos);
  CHECK(printed.find("Algorithmic delay") != std::string::npos);
  const std::string svg = read_file(out + "/cdf.svg");
  CHECK(svg.rfind("<svg", 0) == 0);
  CHECK(svg.find("infer -&gt; sink, stress") != std::string::npos);
  CHECK(read_file(out + "/machine.txt").find("command: ") != std::string::npos);

  // --duration: the stream ends after 2 s of signal, inside the first 5-s gesture: windows of
  // 150 samples every 50 over 2000 samples, 38 of them, all of the first recording.
  const std::string cut = dir + "/cut";
  test::run_tool(dir, "bench-cut", {"bench", "latency", graph, "infer.model_file=" + dir + "/lda.myom",
                                    "ingest.source=" + two_gestures, "--duration", "2", "--rate", "4", "--out", cut,
                                    "--work-dir", dir + "/work-cut"});
  const auto records = sink::read_records_csv(cut + "/normal/records.csv");
  CHECK(check_sums(records, 4) == 38);
  for (const auto& r : records) CHECK(r.recording_id == 1000);
  CHECK_FALSE(std::filesystem::exists(cut + "/stress"));
}
