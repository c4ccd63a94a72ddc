// `myoflow demo`: the main job of the README. Calibrates an LDA on the bundled participant's
// `train` block (myoflow extract, then myoflow model fit-lda: the classic baseline), then
// launches the graph (pipeline::launch, as `myoflow launch` does)
//   ingest (the bundled `test` block) -> filter -> features -> infer (that LDA) -> sink
// which ends by itself at the end of the stream; the sink prints the accuracy against the
// recorded gestures and the per-stage, per-hop latency report.

#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"

namespace myoflow::tool {
using namespace runtime;

std::string make_work_dir(const std::string& requested, const char* prefix) {
  if (!requested.empty()) {
    std::filesystem::create_directories(requested);
    return requested;
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / (std::string(prefix) + "-XXXXXX")).string();
  if (mkdtemp(tmpl.data()) == nullptr) throw Error(Exit::unavailable, "cannot create a folder under /tmp");
  return tmpl;
}

void print_node_outputs(const pipeline::Graph& g, const std::string& work_dir) {
  for (const auto& n : g.nodes) {
    const std::string path = work_dir + "/" + n.id + ".out";
    if (!std::filesystem::exists(path)) continue;
    if (const std::string out = read_file(path); !out.empty()) fmt::print("\n{}", out);
  }
  fmt::print("logs: {}\n", work_dir);
}

namespace {

// The demo graph, written out here rather than read from pipeline/graphs/ so that the demo runs
// from an installed copy too.
pipeline::Graph demo_graph(const DemoOptions& o, const std::string& model_file) {
  const std::string t = o.transport;
  auto node = [](std::string id, std::vector<std::pair<std::string, std::string>> params) {
    pipeline::Node n;
    n.id = id;
    n.stage = id;
    for (auto& [k, v] : params) n.params.push_back({k, v, {"myoflow demo", 0, 0}});
    return n;
  };
  pipeline::Graph g;
  g.name = "demo";
  g.file = "myoflow demo";
  g.nodes = {
      node("sink", {{"in", "predictions"}, {"in.transport", t}, {"in.depth", "64"}, {"type", "Prediction"}}),
      node("infer", {{"in", "features"}, {"in.transport", t}, {"out", "predictions"}, {"out.transport", t},
                     {"model_file", model_file}, {"wait_for_subscribers_s", "10"}}),
      node("features", {{"in", "filtered"}, {"in.transport", t}, {"out", "features"}, {"out.transport", t},
                        {"sets", o.features}, {"wait_for_subscribers_s", "10"}}),
      node("filter", {{"in", "raw"}, {"in.transport", t}, {"out", "filtered"}, {"out.transport", t},
                      {"wait_for_subscribers_s", "10"}}),
      node("ingest", {{"source", o.source}, {"out", "raw"}, {"out.transport", t}, {"pace", o.pace}}),
  };
  return g;
}

}  // namespace

int run_demo(const DemoOptions& o) {
  if (o.transport != "iox" && o.transport != "dds")
    throw Error(Exit::usage, "--transport {} is not one of iox, dds", o.transport);
  const std::string dir = make_work_dir(o.work_dir, "myoflow-demo");
  const std::string bin = executable_dir();
  // Calibration: features of the labelled session, and an LDA on them.
  for (const auto& [name, argv] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"calibrate-extract",
            {bin + "/myoflow", "extract", "--source", o.train_source, "--features", o.features, "--out", dir + "/train"}},
           {"calibrate-fit",
            {bin + "/myoflow", "model", "fit-lda", "--features", dir + "/train/" + o.features + ".npy", "--labels",
             dir + "/train/labels.npy", "--feature-set", o.features, "--training-data", o.train_source, "--out",
             dir + "/lda.myom"}}}) {
    ChildProcess::Options po;
    po.stdout_path = dir + "/" + name + ".out";
    po.stderr_path = dir + "/" + name + ".log";
    auto p = ChildProcess::spawn(argv, po);
    const auto code = p.wait(600);
    if (!code || *code != 0)
      throw Error(Exit::software, "calibration step '{}' failed; its log:\n{}", name, read_file(po.stderr_path));
    const std::string out = read_file(po.stdout_path);
    log::info("{}", out.substr(0, out.find('\n')));
  }
  const auto g = demo_graph(o, dir + "/lda.myom");
  pipeline::LaunchOptions lo;
  lo.bin_dir = bin;
  lo.work_dir = dir;
  lo.timeout_s = o.timeout_s;
  const int code = pipeline::launch(g, lo);
  print_node_outputs(g, dir);
  return code;
}

}  // namespace myoflow::tool
