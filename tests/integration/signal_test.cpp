// The signal stages as processes over shared memory: ingest -> filter -> features -> sink on
// the bundled recording give exactly the frames `myoflow extract` computes offline; and a
// feature plug-in built out of tree against the installed package loads and runs in the graph.

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "myoflow/features/registry.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "../unit/support/fixtures.hpp"
#include "harness.hpp"

using namespace myoflow;
using namespace myoflow::runtime;
using myoflow::test::bin;
using myoflow::test::Graph;
using myoflow::test::run_tool;

namespace {

// Lossless edges for an exact comparison: the publisher waits for a slow consumer.
std::vector<std::string> blocking(const std::string& port) {
  return {port + ".overflow=block", port + ".depth=64"};
}
template <class... V> std::vector<std::string> cat(std::vector<std::string> a, const V&... rest) {
  (a.insert(a.end(), rest.begin(), rest.end()), ...);
  return a;
}

void run_graph(Graph& g, const std::string& source, const std::string& sets, const std::vector<std::string>& feature_extra) {
  g.start("sink", cat(std::vector<std::string>{bin("myoflow-sink"), "stage_id=4", "in=features", "type=FeatureFrame",
                                               "dump=" + g.dir + "/online", "sets=" + sets},
                      blocking("in")));
  g.start("features", cat(std::vector<std::string>{bin("myoflow-features"), "stage_id=3", "in=filtered", "out=features",
                                                   "sets=" + sets, "wait_for_subscribers_s=10"},
                          blocking("in"), blocking("out"), feature_extra));
  g.start("filter", cat(std::vector<std::string>{bin("myoflow-filter"), "stage_id=2", "in=raw", "out=filtered",
                                                 "wait_for_subscribers_s=10"},
                        blocking("in"), blocking("out")));
  g.start("ingest",
          cat(std::vector<std::string>{bin("myoflow-ingest"), "stage_id=1", "source=" + source, "pace=fast", "out=raw"},
              blocking("out")));
  g.finish();
}

void extract(const Graph& g, const std::string& source, const std::string& sets, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"extract", "--source", source, "--features", sets, "--out", g.dir + "/offline"};
  args.insert(args.end(), extra.begin(), extra.end());
  run_tool(g.dir, "extract", args);
}

void same_arrays(const std::string& a, const std::string& b) {
  INFO(a << " vs " << b);
  const auto x = read_npy(a), y = read_npy(b);
  REQUIRE(x.shape == y.shape);
  REQUIRE(x.size() > 0);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < x.size(); ++i) differing += (x.values[i] != y.values[i]) ? 1 : 0;
  CHECK(differing == 0);
}

}  // namespace

TEST_SUITE("integration.signal") {

TEST_CASE("ingest -> filter -> features over shared memory equals myoflow extract bit for bit on the bundled recording") {
  Graph g("myoflow-signal");
  const std::string source = "bundled:?split=test&cycles=0";
  const std::string sets = "spectrogram,tsd,htd";
  extract(g, source, sets, {"--filter", "streaming"});
  run_graph(g, source, sets, {});
  for (const std::string f : {"spectrogram.npy", "tsd.npy", "htd.npy", "labels.npy", "windows.npy"})
    same_arrays(g.dir + "/offline/" + f, g.dir + "/online/" + f);
  // Gesture labels of the 11 recordings of cycle 0 come through in protocol order 0..10.
  const auto labels = read_npy(g.dir + "/online/labels.npy");
  CHECK(labels.values.front() == 0);
  CHECK(labels.values.back() == 10);
}

TEST_CASE("a plug-in built against the installed package loads and runs in a graph") {
  const std::string plugin = std::string(MYOFLOW_PLUGIN_SCRATCH) + "/build/libmyoflow_feature_mav_ratio.so";
  REQUIRE_MESSAGE(std::filesystem::exists(plugin), "the plugin_built test fixture builds it first");
  // Conformance: on the fixture windows it equals MAV per channel over the mean MAV, computed
  // here with the built-in mav set.
  features::Registry& r = features::builtin_registry();
  features::load_plugin(r, plugin);
  const auto windows = test::fixture("filter/windows_filtered.npy");
  auto ratio = r.create("mav_ratio", {10, 150, 1000.0});
  auto mav = r.create("mav", {10, 150, 1000.0});
  std::vector<double> a(10), m(10);
  for (std::size_t w = 0; w < windows.shape[0]; ++w) {
    const features::WindowView v{windows.values.data() + w * 1500, 10, 150, 1000.0};
    ratio->compute(v, a.data());
    mav->compute(v, m.data());
    double mean = 0;
    for (double x : m) mean += x / 10;
    for (std::size_t c = 0; c < 10; ++c) CHECK(a[c] == doctest::Approx(m[c] / mean).epsilon(1e-12));
  }
  // In the graph: the features stage loads it by path and the frames reach the sink.
  Graph g("myoflow-plugin");
  run_graph(g, "bundled:?split=test&cycles=0&gestures=0-1", "mav_ratio", {"plugins=" + plugin});
  const auto online = read_npy(g.dir + "/online/mav_ratio.npy");
  REQUIRE(online.shape.size() == 2);
  CHECK(online.shape[1] == 10);
  CHECK(online.shape[0] > 100);
}

}  // TEST_SUITE
