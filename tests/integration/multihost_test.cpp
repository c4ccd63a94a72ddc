// Two hosts on one machine: pipeline/graphs/two-host.yaml launched as two launchers, one per
// "host", each in its own network namespace, the two joined by a veth pair, DDS between them
// configured by deploy/cyclonedds-multihost.xml (the veth interface only, unicast peers only).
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
#include <sstream>
#include <thread>

#include "myoflow/runtime/process.hpp"

using namespace myoflow::runtime;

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
      binds += "mkdir -p /tmp/" + top + " && mount --bind /proc/self/fd/4/" + top + " /tmp/" + top + " && ";
    }
    const std::string script = "exec 4</tmp && mount -t tmpfs tmpfs /tmp && mount -t tmpfs -o size=1g tmpfs /dev/shm && " +
                               binds + "exec 4<&- && ip link set lo up && echo ready >&3 && exec 3>&- && exec sleep 600";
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
  // Can this process make namespaces and veth pairs? If not, say so and skip.
  if (run({"unshare", "--net", "--mount", "true"}, dir + "/probe.log") != 0 ||
      run({"ip", "link", "add", "mfprobe0", "type", "veth", "peer", "name", "mfprobe1"}, dir + "/probe.log") != 0) {
    MESSAGE("SKIPPED: cannot create network namespaces or a veth pair here (needs CAP_SYS_ADMIN and CAP_NET_ADMIN): "
            << read_file(dir + "/probe.log"));
    return;
  }
  run({"ip", "link", "del", "mfprobe0"}, dir + "/probe.log");

  Host armband = Host::make(dir, dir + "/holder-armband.log");
  Host compute = Host::make(dir, dir + "/holder-compute.log");
  REQUIRE_MESSAGE(armband.holder.wait_ready(10), read_file(dir + "/holder-armband.log"));
  REQUIRE_MESSAGE(compute.holder.wait_ready(10), read_file(dir + "/holder-compute.log"));

  // The "cable": a veth pair, one end in each namespace, 10.77.0.1 <-> 10.77.0.2.
  const std::string net = dir + "/net.log";
  REQUIRE(run({"ip", "link", "add", "mfa", "type", "veth", "peer", "name", "mfb"}, net) == 0);
  REQUIRE(run({"ip", "link", "set", "mfa", "netns", std::to_string(armband.holder.pid())}, net) == 0);
  REQUIRE(run({"ip", "link", "set", "mfb", "netns", std::to_string(compute.holder.pid())}, net) == 0);
  REQUIRE(run(armband.enter({"ip", "addr", "add", "10.77.0.1/24", "dev", "mfa"}), net) == 0);
  REQUIRE(run(compute.enter({"ip", "addr", "add", "10.77.0.2/24", "dev", "mfb"}), net) == 0);
  REQUIRE(run(armband.enter({"ip", "link", "set", "mfa", "up"}), net) == 0);
  REQUIRE(run(compute.enter({"ip", "link", "set", "mfb", "up"}), net) == 0);

  const std::string graph = source_dir + "/pipeline/graphs/two-host.yaml";
  const std::string dds = "file://" + source_dir + "/deploy/cyclonedds-multihost.xml";
  auto launch = [&](const Host& h, const std::string& name, const std::string& iface, std::vector<std::string> extra) {
    std::vector<std::string> argv = {executable_dir() + "/myoflow", "launch", graph, "--host", name,
                                     "--work-dir", dir + "/work-" + name, "--status-every", "1", "--timeout", "120"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    ChildProcess::Options o;
    o.stdout_path = dir + "/" + name + ".out";
    o.stderr_path = dir + "/" + name + ".log";
    o.env = {{"CYCLONEDDS_URI", dds}, {"MYOFLOW_DDS_INTERFACE", iface}, {"MYOFLOW_DDS_PEER_A", "10.77.0.1"},
             {"MYOFLOW_DDS_PEER_B", "10.77.0.2"}};
    return ChildProcess::spawn(h.enter(argv), o);
  };
  // The consuming host first: the armband's filter waits (up to 60 s) for it to be discovered.
  ChildProcess c = launch(compute, "compute", "mfb", {});
  for (int i = 0; i < 300 && read_file(dir + "/compute.log").find("features ready") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE_MESSAGE(read_file(dir + "/compute.log").find("features ready") != std::string::npos,
                  read_file(dir + "/compute.log"));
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
  // Nothing of either host outlives its launcher.
  for (const Host* h : {&armband, &compute}) {
    const std::string left = dir + "/left.log";
    run(h->enter({"sh", "-c", "ls /tmp/myoflow-launch/ 2>/dev/null; ls /dev/shm"}), left);
    CHECK_MESSAGE(read_file(left).find(".state") == std::string::npos, read_file(left));
    CHECK_MESSAGE(read_file(left).find("iceoryx_mgmt") == std::string::npos, read_file(left));
  }
  armband.holder.stop(1);
  compute.holder.stop(1);
}

}  // TEST_SUITE
