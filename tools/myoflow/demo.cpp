// `myoflow demo`: the main job of the README. Calibrates an LDA on the bundled participant's
// `train` block (myoflow extract, then myoflow model fit-lda: the classic baseline), starts
// RouDi (unless one runs), then the graph
//   ingest (the bundled `test` block) -> filter -> features -> infer (that LDA) -> sink
// from the end upstream, each stage once the one downstream of it is ready; the stream ends by
// itself, every stage drains and exits, and the sink prints the accuracy against the recorded
// gestures and the per-stage, per-hop latency report.
// (The graph launcher, `myoflow launch`, generalises this to any graph file.)

#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"

namespace myoflow::tool {
using namespace runtime;

namespace {

std::string make_work_dir(const std::string& requested) {
  if (!requested.empty()) {
    std::filesystem::create_directories(requested);
    return requested;
  }
  std::string tmpl = (std::filesystem::temp_directory_path() / "myoflow-demo-XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) throw Error(Exit::unavailable, "cannot create a folder under /tmp");
  return tmpl;
}

struct Stage {
  std::string name;
  ChildProcess process;
};

}  // namespace

int run_demo(const DemoOptions& o) {
  if (o.transport != "iox" && o.transport != "dds")
    throw Error(Exit::usage, "--transport {} is not one of iox, dds", o.transport);
  const std::string dir = make_work_dir(o.work_dir);
  ensure_dds_config(DdsConfig::shm);  // inherited by every stage: loopback only
  Roudi roudi;
  if (roudi_running()) {
    log::info("using the RouDi already running");
  } else {
    roudi = Roudi::start(default_mempools(), dir);
    log::info("started RouDi (log {})", roudi.log_path());
  }
  const std::string bin = executable_dir();
  const std::string t = o.transport;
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
    log::info("{}", read_file(po.stdout_path).substr(0, read_file(po.stdout_path).find('\n')));
  }
  const std::vector<std::pair<std::string, std::vector<std::string>>> graph = {
      {"sink", {bin + "/myoflow-sink", "name=sink", "stage_id=5", "in=predictions", "in.transport=" + t,
                "type=Prediction", "in.depth=64"}},
      {"infer",
       {bin + "/myoflow-infer", "name=infer", "stage_id=4", "in=features", "in.transport=" + t, "out=predictions",
        "out.transport=" + t, "model_file=" + dir + "/lda.myom", "wait_for_subscribers_s=10"}},
      {"features",
       {bin + "/myoflow-features", "name=features", "stage_id=3", "in=filtered", "in.transport=" + t, "out=features",
        "out.transport=" + t, "sets=" + o.features, "wait_for_subscribers_s=10"}},
      {"filter",
       {bin + "/myoflow-filter", "name=filter", "stage_id=2", "in=raw", "in.transport=" + t, "out=filtered",
        "out.transport=" + t, "wait_for_subscribers_s=10"}},
      {"ingest",
       {bin + "/myoflow-ingest", "name=ingest", "stage_id=1", "source=" + o.source, "out=raw", "out.transport=" + t,
        "pace=" + o.pace}},
  };
  std::vector<Stage> stages;
  for (const auto& [name, argv] : graph) {
    ChildProcess::Options po;
    po.stderr_path = dir + "/" + name + ".log";
    po.stdout_path = dir + "/" + name + ".out";
    po.ready_pipe = true;
    stages.push_back({name, ChildProcess::spawn(argv, po)});
    if (!stages.back().process.wait_ready(30))
      throw Error(Exit::unavailable, "stage '{}' did not report ready; its log:\n{}", name, read_file(po.stderr_path));
    log::info("{} ready (pid {})", name, stages.back().process.pid());
  }
  // The sink ends at the end of the stream.
  const auto sink_code = stages[0].process.wait(o.timeout_s);
  if (!sink_code) log::error("the sink did not see the end of the stream within {} s: stopping the graph", o.timeout_s);
  int worst = sink_code.value_or(static_cast<int>(Exit::software));
  for (auto& s : stages) {
    const auto exited = s.process.wait(5);
    const int code = exited ? *exited : s.process.stop(5);
    if (code != 0) {
      log::error("stage '{}' exited with {}; its log: {}/{}.log", s.name, code, dir, s.name);
      worst = std::max(worst, code);
    }
  }
  fmt::print("\n{}", read_file(dir + "/sink.out"));
  fmt::print("logs: {}\n", dir);
  return worst;
}

}  // namespace myoflow::tool
