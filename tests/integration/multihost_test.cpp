// Two hosts on one machine: pipeline/graphs/two-host.yaml (and two-host-selfcal.yaml: the live
// path on one host, relabel and adapt on the other, the adapted model crossing back) launched as
// two launchers, one per "host", each in its own network namespace, the two joined by a veth
// pair, DDS between them configured by deploy/cyclonedds-multihost.xml (the veth interface only,
// unicast peers only).
//
// Why not `ip netns add`: it keeps its namespaces as bind mounts under /run/netns, and /run is
// the real machine's (isolate.sh gives this test a private /tmp and /dev/shm, not /run), so a
// crashed test would leave /run/netns entries behind on the host. Instead each "host" is a
// holder process made by `unshare --net --mount`: its own network namespace, and its own /tmp
// and /dev/shm (so each host runs its own RouDi, as two machines would). The veth ends are moved
// into the holders with `ip link set <dev> netns <pid>`, and commands run inside with
// `nsenter --target <pid> --net --mount`. The namespaces, the veth pair and the mounts vanish when
// the holders exit: on success, on failure (their ChildProcess destructors kill them) and at the
// latest when isolate.sh's PID namespace ends. Nothing leaves the two namespaces: they hold only
// lo and their veth end, and Cyclone sends to the two 10.77.0.x peers on the veth only.
//
// Without the privilege to make namespaces (no CAP_SYS_ADMIN / CAP_NET_ADMIN) the case prints why
// and passes without running (docs/operating.md, "Running across two hosts").

#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>

#include "harness.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow::runtime;
using myoflow::test::run_tool;

namespace {

const std::string source_dir = MYOFLOW_SOURCE_DIR;

// Runs a command to its end with its output in `log`; its exit code.
int run(const std::vector<std::string>& argv, const std::string& log) {
  ChildProcess::Options o;
  o.stdout_path = log;
  o.stderr_path = log;
  auto p = ChildProcess::spawn(argv, o);
  const auto code = p.wait(30);
  return code ? *code : -1;
}

// A "host": a process in new network and mount namespaces with private /tmp and /dev/shm, in
// which the folders below /tmp that the test needs (its own, and the build or source tree if
// they live there) are bound back in, as isolate.sh does.
struct Host {
  ChildProcess holder;
  std::string ns_args;  // for nsenter

  static Host make(const std::string& dir, const std::string& log) {
    std::string binds;
    for (const std::string& path : {dir, executable_dir(), source_dir}) {
      if (path.rfind("/tmp/", 0) != 0) continue;
      std::string top = path.substr(5);
      top = top.substr(0, top.find('/'));
      binds += "mkdir -p /tmp/" + top + " && mount --rbind /mnt/old-tmp/" + top + " /tmp/" + top + " && ";
    }
    // The old /tmp is kept reachable under /mnt with --rbind, mounts included: a folder that is
    // itself a bind mount there (isolate.sh binds a tree that lives under /tmp, as a CI clone
    // may) would show as its empty mount point through a plain path into the old /tmp.
    const std::string script =
        "mount -t tmpfs tmpfs /mnt && mkdir /mnt/old-tmp && mount --rbind /tmp /mnt/old-tmp && "
        "mount -t tmpfs tmpfs /tmp && mount -t tmpfs -o size=1g tmpfs /dev/shm && " +
        binds + "umount -l /mnt && ip link set lo up && echo ready >&3 && exec 3>&- && exec sleep 600";
    ChildProcess::Options o;
    o.stdout_path = log;
    o.stderr_path = log;
    o.ready_pipe = true;
    Host h;
    h.holder = ChildProcess::spawn({"unshare", "--net", "--mount", "--propagation", "private", "sh", "-c", script}, o);
    return h;
  }
  std::vector<std::string> enter(std::vector<std::string> argv) const {
    argv.insert(argv.begin(), {"nsenter", "--target", std::to_string(holder.pid()), "--net", "--mount", "--"});
    return argv;
  }
};

// Two "hosts" joined by a veth pair ("the cable"), 10.77.0.1 (mfa) <-> 10.77.0.2 (mfb); null,
// after saying why, where this process may not make namespaces or veth pairs.
struct TwoHosts {
  std::string dir;
  Host a, b;  // a: 10.77.0.1 on mfa, b: 10.77.0.2 on mfb

  static std::unique_ptr<TwoHosts> make(const std::string& dir) {
    if (run({"unshare", "--net", "--mount", "true"}, dir + "/probe.log") != 0 ||
        run({"ip", "link", "add", "mfprobe0", "type", "veth", "peer", "name", "mfprobe1"}, dir + "/probe.log") != 0) {
      MESSAGE("SKIPPED: cannot create network namespaces or a veth pair here (needs CAP_SYS_ADMIN and CAP_NET_ADMIN): "
              << read_file(dir + "/probe.log"));
      return nullptr;
    }
    run({"ip", "link", "del", "mfprobe0"}, dir + "/probe.log");
    auto t = std::make_unique<TwoHosts>();
    t->dir = dir;
    t->a = Host::make(dir, dir + "/holder-a.log");
    t->b = Host::make(dir, dir + "/holder-b.log");
    REQUIRE_MESSAGE(t->a.holder.wait_ready(10), read_file(dir + "/holder-a.log"));
    REQUIRE_MESSAGE(t->b.holder.wait_ready(10), read_file(dir + "/holder-b.log"));
    const std::string net = dir + "/net.log";
    REQUIRE(run({"ip", "link", "add", "mfa", "type", "veth", "peer", "name", "mfb"}, net) == 0);
    REQUIRE(run({"ip", "link", "set", "mfa", "netns", std::to_string(t->a.holder.pid())}, net) == 0);
    REQUIRE(run({"ip", "link", "set", "mfb", "netns", std::to_string(t->b.holder.pid())}, net) == 0);
    REQUIRE(run(t->a.enter({"ip", "addr", "add", "10.77.0.1/24", "dev", "mfa"}), net) == 0);
    REQUIRE(run(t->b.enter({"ip", "addr", "add", "10.77.0.2/24", "dev", "mfb"}), net) == 0);
    REQUIRE(run(t->a.enter({"ip", "link", "set", "mfa", "up"}), net) == 0);
    REQUIRE(run(t->b.enter({"ip", "link", "set", "mfb", "up"}), net) == 0);
    return t;
  }
  /// `myoflow launch graph --host name` inside h, under the multi-host DDS configuration on iface;
  /// its stdout in dir/<name>.out, stderr in dir/<name>.log, the node logs' work folder dir/work-<name>.
  ChildProcess launch(const Host& h, const std::string& graph, const std::string& name, const std::string& iface,
                      const std::vector<std::string>& extra, int timeout_s = 120) const {
    std::vector<std::string> argv = {executable_dir() + "/myoflow", "launch", graph, "--host", name, "--work-dir",
                                     dir + "/work-" + name, "--status-every", "1", "--timeout", std::to_string(timeout_s)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    ChildProcess::Options o;
    o.stdout_path = dir + "/" + name + ".out";
    o.stderr_path = dir + "/" + name + ".log";
    o.env = {{"CYCLONEDDS_URI", "file://" + source_dir + "/deploy/cyclonedds-multihost.xml"},
             {"MYOFLOW_DDS_INTERFACE", iface}, {"MYOFLOW_DDS_PEER_A", "10.77.0.1"}, {"MYOFLOW_DDS_PEER_B", "10.77.0.2"}};
    return ChildProcess::spawn(h.enter(argv), o);
  }
  /// Waits until dir/<name>.log says `what`.
  bool wait_log(const std::string& name, const std::string& what, int seconds = 15) const {
    return myoflow::test::wait_for_text(dir + "/" + name + ".log", what, seconds);
  }
  /// Nothing of either host outlives its launcher: no state file, no RouDi segment.
  void check_nothing_left() const {
    for (const Host* h : {&a, &b}) {
      const std::string left = dir + "/left.log";
      run(h->enter({"sh", "-c", "ls /tmp/myoflow-launch/ 2>/dev/null; ls /dev/shm"}), left);
      CHECK_MESSAGE(read_file(left).find(".state") == std::string::npos, read_file(left));
      CHECK_MESSAGE(read_file(left).find("iceoryx_mgmt") == std::string::npos, read_file(left));
    }
  }
  ~TwoHosts() {
    a.holder.stop(1);
    b.holder.stop(1);
  }
};

// The first group of `pattern` in text (required).
std::string find(const std::string& text, const std::string& pattern) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(text, m, std::regex(pattern)), "no '" << pattern << "' in:\n" << text);
  return m[1];
}

// Milliseconds of the day of a log line's "HH:MM:SS.mmm" stamp.
long stamp_ms(const std::string& line) {
  return ((std::stol(line.substr(0, 2)) * 60 + std::stol(line.substr(3, 2))) * 60 + std::stol(line.substr(6, 2))) * 1000 +
         std::stol(line.substr(9, 3));
}

// The line of the sink's report that starts with `hop` and names `to`, split in words.
std::vector<std::string> hop_line(const std::string& report, const std::string& to) {
  std::stringstream ss(report);
  for (std::string line; std::getline(ss, line);) {
    std::stringstream ws(line);
    std::vector<std::string> w;
    for (std::string x; ws >> x;) w.push_back(x);
    // hop <from, maybe two words> -> <to> count p50 p90 p99 max: from "->" on
    const auto arrow = std::find(w.begin(), w.end(), "->");
    if (!w.empty() && w[0] == "hop" && arrow != w.end() && w.end() - arrow >= 7 && arrow[1] == to) {
      std::vector<std::string> out = {"hop", std::string()};
      for (auto it = w.begin() + 1; it != arrow; ++it) out[1] += (out[1].empty() ? "" : " ") + *it;
      out.insert(out.end(), arrow, w.end());
      return out;  // hop, from, ->, to, count, p50, p90, p99, max
    }
  }
  return {};
}

}  // namespace

TEST_SUITE("integration.multihost") {

TEST_CASE("two hosts in two network namespaces joined by a veth pair: data crosses over DDS, latency measured") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-multihost").string();
  std::filesystem::create_directories(dir);
  auto hosts = TwoHosts::make(dir);
  if (!hosts) return;
  const Host& armband = hosts->a;
  const Host& compute = hosts->b;
  const std::string graph = source_dir + "/pipeline/graphs/two-host.yaml";
  auto launch = [&](const Host& h, const std::string& name, const std::string& iface, std::vector<std::string> extra) {
    return hosts->launch(h, graph, name, iface, extra);
  };
  // The consuming host first: the armband's filter waits (up to 60 s) for it to be discovered.
  ChildProcess c = launch(compute, "compute", "mfb", {});
  REQUIRE_MESSAGE(hosts->wait_log("compute", "features ready"), read_file(dir + "/compute.log"));
  ChildProcess a = launch(armband, "armband", "mfa", {});

  const auto code_a = a.wait(150);
  const auto code_c = c.wait(60);
  const std::string log_a = read_file(dir + "/armband.log"), log_c = read_file(dir + "/compute.log");
  REQUIRE_MESSAGE(code_a.has_value(), log_a);
  REQUIRE_MESSAGE(code_c.has_value(), log_c);
  CHECK_MESSAGE(*code_a == 0, log_a);
  CHECK_MESSAGE(*code_c == 0, log_c);
  // Each launcher ran its own host's nodes only, with its own RouDi, and saw the config as multi-host.
  CHECK(log_a.find("ingest ready") != std::string::npos);
  CHECK(log_a.find("sink ready") == std::string::npos);
  CHECK(log_c.find("sink ready") != std::string::npos);
  CHECK(log_c.find("ingest ready") == std::string::npos);
  CHECK(log_c.find("NOT loopback-only") != std::string::npos);
  CHECK(log_c.find("shared memory off") != std::string::npos);

  const std::string report = read_file(dir + "/compute.out");
  INFO(report);
  CHECK(report.find("sink: ") != std::string::npos);
  CHECK(report.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);  // everything crossed
  const auto hop = hop_line(report, "features");
  REQUIRE_MESSAGE(hop.size() >= 8, "no hop into features in the sink's report");
  CHECK(std::stol(hop[4]) > 100);  // windows that crossed the veth
  MESSAGE("veth hop " << hop[1] << " -> features over DDS/UDP: count " << hop[4] << ", p50 " << hop[5] << " us, p90 "
                      << hop[6] << " us, p99 " << hop[7] << " us");
  hosts->check_nothing_left();
}


TEST_CASE("two hosts: the live path on one, relabel and adapt on the other, an adapted model crosses back and is swapped in") {
  const std::string dir = (std::filesystem::temp_directory_path() / "myoflow-multihost-selfcal").string();
  std::filesystem::remove_all(dir);  // adapt's store would resume
  std::filesystem::create_directories(dir);
  auto hosts = TwoHosts::make(dir);
  if (!hosts) return;
  // The model and the source data, in the graph's settings.data_dir (both "hosts" see dir).
  const std::string data = dir + "/data";
  std::filesystem::create_directories(data);
  run_tool(dir, "train", {"train", "--source", "bundled:?split=train", "--features", "tsd", "--arch", "tsd-dnn",
                          "--max-epochs", "20", "--out", data + "/selfcal-start.myom"});
  run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train", "--features", "tsd", "--out",
                            data + "/selfcal-source"});
  const std::string graph = source_dir + "/pipeline/graphs/two-host-selfcal.yaml";
  auto extra = [&](const std::string& name) {
    // As selfcal_test.cpp: adapt every 60 s of data (about 6 s at pace x10), 5 epochs; a genuine
    // 5-epoch candidate may lose a few points of source accuracy, so the guard's bound lets it through.
    return std::vector<std::string>{"settings.data_dir=" + data, "settings.log_dir=" + dir + "/logs-" + name,
                                    "adapt.policy=every:60", "adapt.max_epochs=5", "adapt.guard_max_drop=0.2",
                                    "adapt.guard_max_prior_increase=0.1"};
  };
  // The trainer first: its inputs come from the armband, which starts streaming once its own nodes are ready.
  ChildProcess trainer = hosts->launch(hosts->b, graph, "trainer", "mfb", extra("trainer"), 200);
  REQUIRE_MESSAGE(hosts->wait_log("trainer", "relabel ready", 60), read_file(dir + "/trainer.log"));
  ChildProcess armband = hosts->launch(hosts->a, graph, "armband", "mfa", extra("armband"), 200);

  const auto code_a = armband.wait(220);
  const auto code_t = trainer.wait(120);
  const std::string log_a = read_file(dir + "/armband.log"), log_t = read_file(dir + "/trainer.log");
  REQUIRE_MESSAGE(code_a.has_value(), log_a);
  REQUIRE_MESSAGE(code_t.has_value(), log_t);
  const std::string infer_log = read_file(dir + "/logs-armband/infer.log");
  const std::string adapt_log = read_file(dir + "/logs-trainer/adapt.log");
  CHECK_MESSAGE(*code_a == 0, log_a << infer_log);
  CHECK_MESSAGE(*code_t == 0, log_t << adapt_log);
  // Each host ran its own nodes, its logs where settings.log_dir says (the work folder keeps stdout).
  CHECK(log_a.find("infer ready") != std::string::npos);
  CHECK(log_a.find("adapt ready") == std::string::npos);
  CHECK(log_t.find("adapt ready") != std::string::npos);
  CHECK(log_t.find("ingest ready") == std::string::npos);
  CHECK(log_a.find("the nodes' logs are in " + dir + "/logs-armband (settings.log_dir)") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/work-armband/infer.log"));
  CHECK(std::filesystem::exists(dir + "/logs-armband/sink.out"));

  // A model adapted on the trainer crossed back (1 MiB ModelUpdate over DDS/UDP) and was swapped in.
  {
    INFO(adapt_log);
    INFO(infer_log);
    CHECK(adapt_log.find("published model v2") != std::string::npos);
    CHECK(std::stoul(find(infer_log, R"((\d+) model swaps)")) >= 1);
    CHECK(find(infer_log, R"((\d+) updates rejected)") == "0");
  }
  // The sink saw every window, each naming the model that served it, more than one version.
  const std::string report = read_file(dir + "/armband.out");
  std::size_t versions = 0;
  {
    INFO(report);
    CHECK(report.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
    const auto windows = std::stoul(find(report, R"(over (\d+) windows with a ground-truth label)"));
    CHECK(windows > 4000);
    std::size_t counted = 0;
    const std::regex per_version(R"(model version (\d+): (\d+) windows)");
    for (auto it = std::sregex_iterator(report.begin(), report.end(), per_version); it != std::sregex_iterator(); ++it) {
      counted += std::stoul((*it)[2]);
      ++versions;
    }
    CHECK(counted == windows);
    CHECK(versions >= 2);
  }
  MESSAGE("the armband's sink: " << find(report, R"((over \d+ windows with a ground-truth label[^\n]*))") << "; "
                                 << versions << " model versions served; infer: " << find(infer_log, R"((\d+ model swaps))"));
  // How long the crossing took: adapt's "published model v2" to infer's "model version 2 ... ready
  // to swap in" (parsed and checked there), from the two logs' millisecond stamps (one clock).
  std::smatch pub, got;
  const std::regex published(R"((\d\d:\d\d:\d\d\.\d\d\d) [^\n]*published model v2 \((\d+) bytes\))");
  const std::regex ready(R"((\d\d:\d\d:\d\d\.\d\d\d) [^\n]*model version 2 \([^\n]*ready to swap in)");
  if (std::regex_search(adapt_log, pub, published) && std::regex_search(infer_log, got, ready))
    MESSAGE("model v2 (" << pub[2] << " bytes of model in a " << sizeof(myoflow::msg::ModelUpdate)
                         << " B ModelUpdate) from adapt's publish to infer's ready-to-swap: "
                         << stamp_ms(got[1]) - stamp_ms(pub[1]) << " ms across the veth");
  MESSAGE(find(adapt_log, R"((live-path latency .*))"));
  hosts->check_nothing_left();
}

}  // TEST_SUITE
