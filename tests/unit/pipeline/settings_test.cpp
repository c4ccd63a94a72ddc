// Graph-wide settings: settings.log_dir and settings.data_dir (graph.hpp), their ${data_dir}
// substitution, their command-line overrides, and what graph check and the preflight say of them.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/graph.hpp"
#include "myoflow/pipeline/preflight.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::pipeline;

namespace {

const std::string own = std::string(MYOFLOW_SOURCE_DIR) + "/tests/unit/pipeline/graphs/";

std::string errors_of(const CheckResult& r) {
  std::string all;
  for (const auto& d : r.errors) all += d.text() + "\n";
  return all;
}

bool any_has(const std::vector<std::string>& v, const std::string& what) {
  for (const auto& s : v)
    if (s.find(what) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_SUITE("pipeline.settings") {

TEST_CASE("log_dir and data_dir are read with their places, and default to none") {
  const auto g = load_graph(own + "settings.yaml");
  CHECK(g.log_dir == "logs/settings");
  CHECK(g.data_dir == "/tmp");
  CHECK(g.log_dir_place.line == 3);
  CHECK(g.log_dir_place.column == 12);
  CHECK(g.data_dir_place.line == 4);
  // Kept as written: substituted where it is used.
  CHECK(g.nodes[1].param("source")->value == "${data_dir}/a.csv");
  const auto plain = load_graph(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/signal.yaml");
  CHECK(plain.log_dir.empty());
  CHECK(plain.data_dir.empty());
}

TEST_CASE("a malformed setting is refused while loading, with its place") {
  CHECK_THROWS_WITH_AS(load_graph(own + "settings_empty_log_dir.yaml"),
                       doctest::Contains("settings_empty_log_dir.yaml:3:12: settings.log_dir is empty"), Error);
  CHECK_THROWS_WITH_AS(load_graph(own + "settings_node_named_settings.yaml"),
                       doctest::Contains("settings_node_named_settings.yaml:3:9: a node cannot be called 'settings'"),
                       Error);
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-settings-unit").string();
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir + "/list.yaml") << "graph: bad\nsettings:\n  data_dir: [a, b]\nnodes:\n  - { id: sink, stage: sink }\n";
    std::ofstream(dir + "/domain.yaml") << "graph: bad\nsettings:\n  dds_domain: 300\nnodes:\n  - { id: sink, stage: sink }\n";
    std::ofstream(dir + "/key.yaml") << "graph: bad\nsettings:\n  logdir: x\nnodes:\n  - { id: sink, stage: sink }\n";
  }
  CHECK_THROWS_WITH_AS(load_graph(dir + "/list.yaml"), doctest::Contains("list.yaml:3:13: settings.data_dir must be a single value"),
                       Error);
  CHECK_THROWS_WITH_AS(load_graph(dir + "/domain.yaml"), doctest::Contains("domain.yaml:3:15: settings.dds_domain must be a number 0..230"),
                       Error);
  CHECK_THROWS_WITH_AS(load_graph(dir + "/key.yaml"),
                       doctest::Contains("key.yaml:3:3: unknown key 'logdir' in settings; known keys: cpu_dma_latency_us, "
                                         "data_dir, dds_domain, hosts, log_dir, roudi, roudi_priority, shm_group"),
                       Error);
}

TEST_CASE("settings.key=value on the command line sets a graph-wide setting") {
  auto g = load_graph(own + "settings.yaml");
  apply_overrides(g, {"settings.data_dir=/srv/emg", "settings.log_dir=/var/log/x", "settings.roudi=external",
                      "settings.dds_domain=7", "ingest.pace=fast"});
  CHECK(g.data_dir == "/srv/emg");
  CHECK(g.data_dir_place.file == "command line");
  CHECK(g.log_dir == "/var/log/x");
  CHECK(g.roudi == "external");
  CHECK(g.dds_domain == 7);
  CHECK(g.nodes[1].param("pace")->value == "fast");
  CHECK_THROWS_WITH_AS(apply_overrides(g, {"settings.hosts=a"}), doctest::Contains("cannot be set from the command line"), Error);
  CHECK_THROWS_AS(apply_overrides(g, {"settings.dds_domain=300"}), Error);
  CHECK_THROWS_AS(apply_overrides(g, {"settings.roudi=maybe"}), Error);
  CHECK_THROWS_AS(apply_overrides(g, {"settings.data_dir="}), Error);
}

TEST_CASE("${data_dir} is substituted in parameters, after the overrides") {
  std::string problem;
  CHECK(substitute("${data_dir}/m.myom", "/srv", problem) == "/srv/m.myom");
  CHECK(substitute("a=${data_dir},b=${data_dir}", "d", problem) == "a=d,b=d");
  CHECK(substitute("no substitution", "", problem) == "no substitution");
  CHECK(problem.empty());
  CHECK(substitute("${data_dir}/m", "", problem) == "${data_dir}/m");
  CHECK(problem.find("settings.data_dir, which the graph does not set") != std::string::npos);
  problem.clear();
  CHECK(substitute("${HOME}/m", "/srv", problem) == "${HOME}/m");
  CHECK(problem.find("'${HOME}' is not a substitution myoflow knows") != std::string::npos);

  auto g = load_graph(own + "settings.yaml");
  CHECK(substituted(g).nodes[1].param("source")->value == "/tmp/a.csv");
  apply_overrides(g, {"settings.data_dir=/srv/emg"});
  CHECK(substituted(g).nodes[1].param("source")->value == "/srv/emg/a.csv");
  apply_overrides(g, {"ingest.source=${data_dir}/b.csv"});
  CHECK(substituted(g).nodes[1].param("source")->value == "/srv/emg/b.csv");
  CHECK_THROWS_WITH_AS(substituted(load_graph(own + "settings_no_data_dir.yaml")),
                       doctest::Contains("settings_no_data_dir.yaml:8:25: node 'ingest', parameter source: ${data_dir}"),
                       Error);
}

TEST_CASE("graph check refuses an unknown substitution, ${data_dir} without data_dir and a folder that is a file") {
  const auto ok = check_graph(load_graph(own + "settings.yaml"), runtime::executable_dir());
  CHECK_MESSAGE(ok.ok(), errors_of(ok));
  const auto none = check_graph(load_graph(own + "settings_no_data_dir.yaml"), runtime::executable_dir());
  REQUIRE_FALSE(none.ok());
  CHECK(none.errors.front().text().find("settings_no_data_dir.yaml:8:25: node 'ingest', parameter source: ${data_dir} "
                                        "names settings.data_dir, which the graph does not set") != std::string::npos);
  const auto unknown = check_graph(load_graph(own + "settings_unknown_substitution.yaml"), runtime::executable_dir());
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.errors.front().text().find("settings_unknown_substitution.yaml:10:25: node 'ingest', parameter source: "
                                           "'${home}' is not a substitution myoflow knows") != std::string::npos);
  auto file = load_graph(own + "settings.yaml");
  apply_overrides(file, {"settings.log_dir=" + own + "settings.yaml"});
  const auto r = check_graph(file, runtime::executable_dir());
  REQUIRE_FALSE(r.ok());
  CHECK(r.errors.front().text() == "command line: settings.log_dir is '" + own + "settings.yaml', which is a file, not a folder");
}

TEST_CASE("the preflight refuses a data_dir that is not a folder here and a log_dir that cannot be created") {
  auto g = load_graph(own + "settings.yaml");
  apply_overrides(g, {"settings.data_dir=/nonexistent/emg", "settings.log_dir=" + own + "settings.yaml/logs"});
  const auto c = check_graph(g, runtime::executable_dir());
  REQUIRE_MESSAGE(c.ok(), errors_of(c));
  const auto r = preflight({&g, &c, "", false});
  CHECK(any_has(r.errors, "data: settings.data_dir '/nonexistent/emg' (command line) is not a folder here"));
  CHECK(any_has(r.errors, "logs: settings.log_dir '" + own + "settings.yaml/logs' (command line) cannot be created here"));
  const auto fine = load_graph(own + "settings.yaml");
  const auto fc = check_graph(fine, runtime::executable_dir());
  const auto f = preflight({&fine, &fc, "", false});
  CHECK_FALSE(any_has(f.errors, "settings."));
  CHECK(any_has(f.notes, "data: ${data_dir} is /tmp"));
  CHECK(any_has(f.notes, "logs: the nodes' logs go to logs/settings"));
}

TEST_CASE("shm_group names the group RouDi runs under, and a name with a space is refused at its place") {
  CHECK(load_graph(own + "settings_shm_group.yaml").shm_group == "myoflow");
  CHECK(load_graph(own + "settings.yaml").shm_group.empty());
  const std::string bad = (std::filesystem::temp_directory_path() / "myoflow-shm-group-bad.yaml").string();
  std::ofstream(bad) << "graph: bad\nsettings:\n  shm_group: \"my group\"\nnodes:\n  - id: sink\n    stage: sink\n";
  try {
    load_graph(bad);
    FAIL("a group name with a space was accepted");
  } catch (const std::exception& e) {
    CHECK(std::string(e.what()).find(bad + ":3:") != std::string::npos);
    CHECK(std::string(e.what()).find("shm_group is a group name") != std::string::npos);
  }
}

TEST_CASE("roudi_priority and cpu_dma_latency_us are read, overridden, and refused out of range at their place") {
  const Graph plain = load_graph(own + "settings.yaml");
  CHECK(plain.roudi_priority == 20);       // RouDi before normal processes unless the graph says otherwise
  CHECK(plain.cpu_dma_latency_us == -1);   // idle states untouched unless asked
  const std::string path = (std::filesystem::temp_directory_path() / "myoflow-sched-settings.yaml").string();
  std::ofstream(path) << "graph: s\nsettings:\n  roudi_priority: 0\n  cpu_dma_latency_us: 0\nnodes:\n  - id: sink\n"
                         "    stage: sink\n";
  Graph g = load_graph(path);
  CHECK(g.roudi_priority == 0);
  CHECK(g.cpu_dma_latency_us == 0);
  apply_overrides(g, {"settings.roudi_priority=30", "settings.cpu_dma_latency_us=-1"});
  CHECK(g.roudi_priority == 30);
  CHECK(g.cpu_dma_latency_us == -1);
  CHECK_THROWS_WITH_AS(apply_overrides(g, {"settings.roudi_priority=100"}), doctest::Contains("0..99"), Error);
  CHECK_THROWS_WITH_AS(apply_overrides(g, {"settings.cpu_dma_latency_us=soon"}), doctest::Contains("-1..1000000"),
                       Error);
  std::ofstream(path) << "graph: s\nsettings:\n  roudi_priority: high\nnodes:\n  - id: sink\n    stage: sink\n";
  CHECK_THROWS_WITH_AS(load_graph(path), doctest::Contains((path + ":3:").c_str()), Error);
  std::filesystem::remove(path);
}

}  // TEST_SUITE
