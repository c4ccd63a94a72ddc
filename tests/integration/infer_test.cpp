// The inference stage in a graph: ingest -> filter -> features -> infer -> sink on the bundled
// recording classifies exactly as `myoflow predict` does offline, and swaps in a new model sent
// as a ModelUpdate while the stream runs, after rejecting a corrupted one.

#include <doctest/doctest.h>

#include <filesystem>
#include <regex>
#include <thread>

#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "harness.hpp"

using namespace myoflow::runtime;
using myoflow::test::bin;
using myoflow::test::Graph;
using myoflow::test::run_tool;

namespace {

// ingest -> filter -> features(htd) -> infer(model) -> sink, every edge lossless (block).
void start_chain(Graph& g, const std::string& source, const std::string& model, const std::string& pace) {
  auto with = [&](std::vector<std::string> a, bool in, bool out) {
    if (in) a.insert(a.end(), {"in.overflow=block", "in.depth=64"});
    if (out) a.insert(a.end(), {"out.overflow=block", "out.depth=64"});
    return a;
  };
  g.start("sink", with({bin("myoflow-sink"), "stage_id=5", "in=predictions", "type=Prediction"}, true, false));
  g.start("infer", with({bin("myoflow-infer"), "stage_id=4", "in=features", "out=predictions", "model_file=" + model,
                         "wait_for_subscribers_s=10"}, true, true));
  g.start("features", with({bin("myoflow-features"), "stage_id=3", "in=filtered", "out=features", "sets=htd",
                            "wait_for_subscribers_s=10"}, true, true));
  g.start("filter", with({bin("myoflow-filter"), "stage_id=2", "in=raw", "out=filtered", "wait_for_subscribers_s=10"},
                         true, true));
  g.start("ingest", with({bin("myoflow-ingest"), "stage_id=1", "source=" + source, "pace=" + pace, "out=raw"}, false, true));
}

std::string find(const std::string& text, const std::string& pattern) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(text, m, std::regex(pattern)), "no '" << pattern << "' in:\n" << text);
  return m[1];
}

}  // namespace

TEST_SUITE("integration.infer") {

TEST_CASE("the infer stage classifies the bundled test cycle exactly as myoflow predict does offline") {
  Graph g("myoflow-infer");
  run_tool(g.dir, "extract-train", {"extract", "--source", "bundled:?split=train", "--features", "htd", "--out", g.dir + "/train"});
  run_tool(g.dir, "fit", {"model", "fit-lda", "--features", g.dir + "/train/htd.npy", "--labels", g.dir + "/train/labels.npy",
                          "--feature-set", "htd", "--out", g.dir + "/lda.myom"});
  const std::string source = "bundled:?split=test&cycles=0";
  run_tool(g.dir, "extract-test", {"extract", "--source", source, "--features", "htd", "--out", g.dir + "/test"});
  const std::string offline = run_tool(g.dir, "predict", {"predict", "--model", g.dir + "/lda.myom", "--features",
                                                          g.dir + "/test/htd.npy", "--labels", g.dir + "/test/labels.npy",
                                                          "--out", g.dir + "/probs.npy"});
  start_chain(g, source, g.dir + "/lda.myom", "fast");
  const std::string online = g.finish();
  const std::string windows = find(offline, R"((\d+) windows in)");
  CHECK(find(online, R"(accuracy ([0-9.]+) %)") == find(offline, R"(accuracy ([0-9.]+) %)"));
  CHECK(find(online, R"(over (\d+) windows with a ground-truth label)") == windows);
  CHECK(find(online, R"(model version 1: (\d+) windows)") == windows);
  CHECK(std::stod(find(offline, R"(accuracy ([0-9.]+) %)")) > 50.0);  // LDA on HTD, 11 gestures: far above chance
}

TEST_CASE("a ModelUpdate is swapped in between windows and a corrupted one is rejected while the old model serves") {
  Graph g("myoflow-swap");
  run_tool(g.dir, "extract-train", {"extract", "--source", "bundled:?split=train", "--features", "htd", "--out", g.dir + "/train"});
  for (const std::string v : {"1", "2"})
    run_tool(g.dir, "fit" + v, {"model", "fit-lda", "--features", g.dir + "/train/htd.npy", "--labels", g.dir + "/train/labels.npy",
                                "--feature-set", "htd", "--version", v, "--out", g.dir + "/lda" + v + ".myom"});
  start_chain(g, "bundled:?split=test&cycles=0&gestures=0-3", g.dir + "/lda1.myom", "x4");  // 20 s of signal in 5 s
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  run_tool(g.dir, "publish-bad", {"model", "publish", g.dir + "/lda2.myom", "--corrupt"});
  run_tool(g.dir, "publish-good", {"model", "publish", g.dir + "/lda2.myom"});
  const std::string online = g.finish();
  CHECK(std::stoul(find(online, R"(model version 1: (\d+) windows)")) > 0);
  CHECK(std::stoul(find(online, R"(model version 2: (\d+) windows)")) > 0);
  CHECK(read_file(g.dir + "/infer.log").find("rejected") != std::string::npos);
  CHECK(find(read_file(g.dir + "/infer.log"), R"((\d+) model swaps)") == "1");
}

}  // TEST_SUITE
