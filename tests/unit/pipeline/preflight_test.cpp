#include "myoflow/pipeline/preflight.hpp"

#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>

#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;
using namespace myoflow::pipeline;

namespace {

const std::string shipped = std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/";

// Sets an environment variable for one scope, and puts the old value back.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value != nullptr)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

struct Checked {
  Graph g;
  CheckResult c;
  explicit Checked(const std::string& file) : g(load_graph(file)), c(check_graph(g, runtime::executable_dir())) {
    REQUIRE(c.ok());
  }
  PreflightResult run(const std::string& host = "", bool roudi = false) const { return preflight({&g, &c, host, roudi}); }
};

bool any_has(const std::vector<std::string>& v, const std::string& what) {
  for (const auto& s : v)
    if (s.find(what) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_SUITE("pipeline.preflight") {

TEST_CASE("the pools of a graph hold every type on its ports, ascending, in RouDi's chunk alignment") {
  const Checked k(shipped + "classify.yaml");
  const auto pools = graph_mempools(k.g, k.c, "", true);
  REQUIRE(pools.size() >= 4);  // SampleBlock, FeatureFrame, Prediction, ModelUpdate, StageStats
  for (std::size_t i = 0; i < pools.size(); ++i) {
    CHECK((pools[i].size + 40) % 8 == 0);
    CHECK(pools[i].count >= 32);
    if (i > 0) CHECK(pools[i].size > pools[i - 1].size);
  }
  for (const auto& p : k.c.ports) {
    const auto need = chunk_bytes(p.type, p.transport);
    CHECK_MESSAGE(std::any_of(pools.begin(), pools.end(), [&](const auto& m) { return m.size == need; }), p.topic);
  }
  CHECK(chunk_bytes("StageStats", "dds") == chunk_bytes("StageStats", "iox") + 64);
  CHECK(pools.back().size == chunk_bytes("ModelUpdate", "iox"));
  CHECK(runtime::shm_bytes(pools) < runtime::shm_bytes(runtime::default_mempools()));
  CHECK_THROWS_AS(chunk_bytes("NoSuchType", "iox"), Error);
}

TEST_CASE("a graph's dds ports need no iceoryx chunks when DDS does not ride shared memory") {
  const Checked k(shipped + "two-host.yaml");
  for (const auto& p : local_shm_ports(k.g, k.c, "armband", false)) CHECK(p.transport == "iox");
  bool dds = false;
  for (const auto& p : local_shm_ports(k.g, k.c, "armband", true)) dds = dds || p.transport == "dds";
  CHECK(dds);
  for (const auto& p : local_shm_ports(k.g, k.c, "compute", true)) CHECK((p.node == "features" || p.node == "sink"));
}

TEST_CASE("RouDi's TOML is read back into its pools") {
  const auto pools = parse_roudi_toml(runtime::read_file(std::string(MYOFLOW_SOURCE_DIR) + "/deploy/roudi.toml"));
  const auto mine = parse_roudi_toml(runtime::render_roudi_toml(runtime::default_mempools()));
  REQUIRE(mine.size() == runtime::default_mempools().size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    CHECK(mine[i].size == runtime::default_mempools()[i].size);
    CHECK(mine[i].count == runtime::default_mempools()[i].count);
  }
  CHECK(pools.size() >= 2);
  CHECK(parse_roudi_toml("[general]\nversion = 1\n").empty());
}

TEST_CASE("preflight of a one-host graph: pools fit, DDS loopback with shared memory, nothing wrong") {
  ScopedEnv uri("CYCLONEDDS_URI", nullptr);
  ScopedEnv free_bytes("MYOFLOW_SHM_FREE_BYTES", "4000000000");
  const Checked k(shipped + "signal.yaml");
  const auto r = k.run();
  CHECK(r.ok());
  CHECK(r.warnings.empty());
  CHECK(any_has(r.notes, "loopback only; shared memory on"));
  CHECK(any_has(r.notes, "RouDi: none running; starting one with pools sized from the graph"));
}

TEST_CASE("preflight errors: /dev/shm too small, DDS file unreadable, RouDi external but absent") {
  const Checked k(shipped + "signal.yaml");
  {
    ScopedEnv free_bytes("MYOFLOW_SHM_FREE_BYTES", "1048576");
    const auto r = k.run();
    REQUIRE(r.errors.size() == 1);
    CHECK(r.errors[0].find("/dev/shm: RouDi needs") != std::string::npos);
    CHECK(r.errors[0].find("mount -o remount,size=1g /dev/shm") != std::string::npos);
  }
  {
    ScopedEnv bad("MYOFLOW_SHM_FREE_BYTES", "lots");
    CHECK_THROWS_WITH_AS(k.run(), doctest::Contains("MYOFLOW_SHM_FREE_BYTES=lots is not a number"), Error);
  }
  {
    ScopedEnv uri("CYCLONEDDS_URI", "file:///nonexistent/x.xml");
    CHECK(any_has(k.run().errors, "names a file that cannot be read"));
  }
  {
    Graph g = k.g;
    g.roudi = "external";
    const auto r = preflight({&g, &k.c, "", false});
    CHECK(any_has(r.errors, "says settings.roudi: external, but no RouDi runs"));
  }
}

TEST_CASE("preflight against a running RouDi whose largest chunk is known") {
  const Checked k(shipped + "classify.yaml");
  {
    ScopedEnv max("MYOFLOW_IOX_MAX_CHUNK_BYTES", "4096");
    const auto r = k.run("", true);
    REQUIRE_FALSE(r.ok());
    CHECK(r.errors[0].find("RouDi: the running RouDi (MYOFLOW_IOX_MAX_CHUNK_BYTES=4096) has no chunk large enough for "
                           "topic 'model' (ModelUpdate over iox, node 'infer')") != std::string::npos);
    CHECK(r.external_max_chunk == std::optional<std::uint64_t>(4096));
  }
  {
    ScopedEnv max("MYOFLOW_IOX_MAX_CHUNK_BYTES", "100000000");
    CHECK(k.run("", true).ok());
  }
}

TEST_CASE("preflight of a multi-host graph wants a DDS configuration that reaches the other host") {
  const Checked k(shipped + "two-host.yaml");
  ScopedEnv free_bytes("MYOFLOW_SHM_FREE_BYTES", "4000000000");
  {
    ScopedEnv uri("CYCLONEDDS_URI", nullptr);  // myoflow's loopback default
    CHECK(any_has(k.run("compute").errors, "has edges between hosts, but the DDS configuration in effect"));
  }
  const std::string multihost = "file://" + std::string(MYOFLOW_SOURCE_DIR) + "/deploy/cyclonedds-multihost.xml";
  ScopedEnv uri("CYCLONEDDS_URI", multihost.c_str());
  {
    ScopedEnv peer_a("MYOFLOW_DDS_PEER_A", nullptr);
    ScopedEnv peer_b("MYOFLOW_DDS_PEER_B", nullptr);
    const auto r = k.run("compute");
    CHECK(r.ok());
    CHECK(any_has(r.notes, "NOT loopback-only"));
    CHECK(any_has(r.notes, "shared memory off"));
    CHECK(any_has(r.notes, "unicast discovery, peers 10.77.0.1 10.77.0.2"));
  }
  {
    ScopedEnv peer_a("MYOFLOW_DDS_PEER_A", "192.168.1.9");  // the armband host is not a peer now
    const auto r = k.run("compute");
    REQUIRE(r.errors.size() == 1);
    CHECK(r.errors[0].find("host 'armband' (10.77.0.1") != std::string::npos);
    CHECK(r.errors[0].find("is not among the unicast peers") != std::string::npos);
  }
  CHECK(choose_host(k.g, "armband") == "armband");
  CHECK_THROWS_WITH_AS(choose_host(k.g, "toaster"), doctest::Contains("runs on hosts armband, compute; 'toaster' is not"), Error);
  CHECK_THROWS_WITH_AS(choose_host(Checked(shipped + "signal.yaml").g, "armband"), doctest::Contains("declares no settings.hosts"),
                       Error);
}

TEST_CASE("the DDS configuration in effect is described: source, interfaces, shared memory") {
  {
    ScopedEnv uri("CYCLONEDDS_URI", nullptr);
    const auto d = dds_config_in_effect();
    CHECK(d.loopback_only);
    CHECK(d.shared_memory);
    CHECK(d.source.find("CYCLONEDDS_URI unset") != std::string::npos);
  }
  {
    ScopedEnv uri("CYCLONEDDS_URI", "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces></General>");
    const auto d = dds_config_in_effect();
    CHECK(d.source == "CYCLONEDDS_URI (inline XML)");
    CHECK(d.loopback_only);
    CHECK_FALSE(d.shared_memory);
  }
  {
    const std::string udp = "file://" + std::string(MYOFLOW_SOURCE_DIR) + "/deploy/cyclonedds-udp.xml";
    ScopedEnv uri("CYCLONEDDS_URI", udp.c_str());
    const auto d = dds_config_in_effect();
    CHECK(d.loopback_only);
    CHECK_FALSE(d.shared_memory);
    CHECK(d.file == std::string(MYOFLOW_SOURCE_DIR) + "/deploy/cyclonedds-udp.xml");
  }
  {
    ScopedEnv uri("CYCLONEDDS_URI", "<General><Interfaces><NetworkInterface name=\"${MYOFLOW_TEST_IF:-eth0}\"/></Interfaces></General>");
    CHECK_FALSE(dds_config_in_effect().loopback_only);
    ScopedEnv iface("MYOFLOW_TEST_IF", "lo");
    CHECK(dds_config_in_effect().loopback_only);
  }
}

TEST_CASE("stale iceoryx files are removed only for processes that no longer run") {
  const auto dir = std::filesystem::temp_directory_path() / ("myoflow-stale-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  for (const std::string& f : std::vector<std::string>{"myoflow_ingest_999999", "myoflow_ingest_999999.lock", "iceoryx_rt_999998_77",
                              "myoflow_me_" + std::to_string(getpid()), "roudi", "unrelated.txt"})
    std::ofstream(dir / f) << "";
  const auto removed = remove_stale_iceoryx_files(dir.string());
  CHECK(removed.size() == 3);
  CHECK(std::filesystem::exists(dir / ("myoflow_me_" + std::to_string(getpid()))));
  CHECK(std::filesystem::exists(dir / "roudi"));
  CHECK(std::filesystem::exists(dir / "unrelated.txt"));
  std::filesystem::remove_all(dir);
}

}  // TEST_SUITE
