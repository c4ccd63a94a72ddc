// `myoflow demo`: the main job of the README. Starts RouDi (unless one runs), then the sink, the
// relay and the ingest of a synthetic signal, each waiting until the one downstream is ready;
// the stream ends by itself, the sink prints its report, and everything is stopped in order.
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
  const std::vector<std::pair<std::string, std::vector<std::string>>> graph = {
      {"sink", {bin + "/myoflow-sink", "name=sink", "stage_id=3", "in=relayed", "in.transport=" + t}},
      {"relay",
       {bin + "/myoflow-relay", "name=relay", "stage_id=2", "in=raw", "in.transport=" + t, "out=relayed",
        "out.transport=" + t, "wait_for_subscribers_s=10"}},
      {"ingest",
       {bin + "/myoflow-ingest", "name=ingest", "stage_id=1", "source=synthetic", "out=raw", "out.transport=" + t,
        fmt::format("duration_s={}", o.duration_s), "pace=" + o.pace}},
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
  // The sink ends at the end of the stream; give it the stream's duration and a margin.
  const auto sink_code = stages[0].process.wait(o.duration_s * 4 + 30);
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
