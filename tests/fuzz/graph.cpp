// Fuzz target: graph files (pipeline graph.cpp, yaml-cpp) and their checks (check.cpp), against
// the stages' own descriptions kept in tests/fuzz/stages/ (`myoflow-<stage> --describe`), so no
// process is started. Also the overrides, the ${data_dir} substitution and the dot output.

#include <filesystem>

#include "fuzz_support.hpp"
#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/graph.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;

namespace {

const std::map<std::string, pipeline::StageInfo>& stages() {
  static const auto s = [] {
    std::map<std::string, pipeline::StageInfo> m;
    for (const auto& e : std::filesystem::directory_iterator(MYOFLOW_FUZZ_STAGES)) {
      const std::string name = e.path().stem().string();
      m.emplace(name, pipeline::parse_description(runtime::read_file(e.path().string()), "myoflow-" + name));
    }
    return m;
  }();
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file("graph");
  const auto& known = stages();
  const std::string& path = file.set(data, size);
  fuzz::refusing([&] {
    pipeline::Graph g = pipeline::load_graph(path);
    fuzz::refusing([&] { pipeline::apply_overrides(g, {"ingest.pace=fast", "settings.data_dir=/srv/emg"}); });
    const pipeline::CheckResult r = pipeline::check_graph(g, known);
    (void)pipeline::to_dot(g, r);
    if (r.ok()) (void)pipeline::substituted(g);
  });
  return 0;
}
