#include "myoflow/pipeline/launcher.hpp"

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <functional>
#include <map>
#include <thread>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"

namespace myoflow::pipeline {
namespace {

std::atomic<int> g_signal{0};
void on_signal(int sig) { g_signal = sig; }  // only a flag: the supervision loop acts on it

// Nodes in the order to start them: a node after every node it feeds (downstream first), so a
// source never publishes into a graph that is not listening yet.
std::vector<const Node*> start_order(const Graph& g, const CheckResult& c) {
  std::map<std::string, std::vector<std::string>> consumers;
  for (const auto& e : c.edges)
    if (e.type != "ModelUpdate") consumers[e.from_node].push_back(e.to_node);
  std::vector<const Node*> order;
  std::map<std::string, bool> placed;
  std::function<void(const Node&)> place = [&](const Node& n) {
    if (placed[n.id]) return;
    placed[n.id] = true;
    for (const auto& id : consumers[n.id])
      for (const auto& m : g.nodes)
        if (m.id == id) place(m);
    order.push_back(&n);
  };
  for (const auto& n : g.nodes) place(n);
  return order;
}

// What a launch started, on disk, so that the next launch of the same graph can find and stop
// what a killed launcher left running (its nodes and RouDi outlive it when it is SIGKILLed).
std::string state_path(const Graph& g) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "myoflow-launch";
  std::filesystem::create_directories(dir);
  std::string name = g.name;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return (dir / (name + ".state")).string();
}

// A live (not zombie) myoflow or RouDi process: a recycled pid of something else is left alone.
bool is_ours(pid_t pid) {
  try {
    const std::string comm = runtime::read_file(fmt::format("/proc/{}/comm", pid));
    const std::string stat = runtime::read_file(fmt::format("/proc/{}/stat", pid));
    const auto close = stat.rfind(')');
    if (close == std::string::npos || close + 2 >= stat.size() || stat[close + 2] == 'Z') return false;
    return comm.rfind("myoflow", 0) == 0 || comm.rfind("iox-roudi", 0) == 0;
  } catch (...) {
    return false;  // gone
  }
}

void remove_stale(const std::string& path) {
  if (!std::filesystem::exists(path)) return;
  std::stringstream ss(runtime::read_file(path));
  std::vector<std::pair<std::string, pid_t>> alive;
  for (std::string what, id; ss >> what >> id;) {
    pid_t pid = 0;
    if (!(ss >> pid)) break;
    if (pid > 1 && is_ours(pid)) alive.emplace_back(what + " " + id, pid);
  }
  for (const auto& [what, pid] : alive) ::kill(pid, SIGTERM);
  for (const auto& [what, pid] : alive) {
    for (int i = 0; i < 100 && is_ours(pid); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (is_ours(pid)) ::kill(pid, SIGKILL);
    log::warn("removed {} (pid {}), left running by an earlier launch that did not stop cleanly", what, pid);
  }
  std::filesystem::remove(path);
  if (!alive.empty()) std::this_thread::sleep_for(std::chrono::seconds(2));  // let RouDi notice its clients are gone
}

void write_state(const std::string& path, pid_t roudi, const std::vector<std::pair<std::string, pid_t>>& nodes) {
  std::string text = roudi > 0 ? fmt::format("roudi - {}\n", roudi) : std::string();
  for (const auto& [id, pid] : nodes) text += fmt::format("node {} {}\n", id, pid);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
  }
  std::filesystem::rename(tmp, path);
}

struct Running {
  const Node* node;
  std::uint16_t stage_id;
  runtime::ChildProcess process;
  int restarts = 0;
  std::optional<int> exit_code;
  bool done = false;
};

}  // namespace

int launch(const Graph& g, const LaunchOptions& o) {
  const CheckResult checked = check_graph(g, o.bin_dir);
  if (!checked.ok()) {
    std::string all;
    for (const auto& d : checked.errors) all += "\n  " + d.text();
    throw Error(Exit::usage, "graph {} does not check:{}", g.file, all);
  }
  std::filesystem::create_directories(o.work_dir);
  const std::string state = state_path(g);
  remove_stale(state);
  runtime::ensure_dds_config(runtime::DdsConfig::shm);  // inherited by every node: loopback only
  runtime::Roudi roudi;
  if (runtime::roudi_running()) {
    log::info("using the RouDi already running");
  } else if (g.roudi == "external") {
    throw Error(Exit::unavailable, "graph {} says settings.roudi: external, but no RouDi runs", g.file);
  } else {
    roudi = runtime::Roudi::start(runtime::default_mempools(), o.work_dir);
    log::info("started RouDi (log {})", roudi.log_path());
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::vector<Running> nodes;
  std::uint16_t next_id = 1;
  for (const Node* n : start_order(g, checked)) nodes.push_back({n, next_id++, {}, 0, {}, false});
  const pid_t roudi_pid = roudi.pid();
  auto save_state = [&] {
    std::vector<std::pair<std::string, pid_t>> pids;
    for (const auto& r : nodes)
      if (r.process.pid() > 0) pids.emplace_back(r.node->id, r.process.pid());
    write_state(state, roudi_pid, pids);
  };
  auto start = [&](Running& r) {
    std::vector<std::string> argv = {o.bin_dir + "/myoflow-" + r.node->stage, "name=" + r.node->id,
                                     "stage_id=" + std::to_string(r.stage_id),
                                     "dds_domain=" + std::to_string(g.dds_domain)};
    for (const auto& p : r.node->params) argv.push_back(p.key + "=" + p.value);
    runtime::ChildProcess::Options po;
    po.stderr_path = o.work_dir + "/" + r.node->id + ".log";
    po.stdout_path = o.work_dir + "/" + r.node->id + ".out";
    po.ready_pipe = true;
    r.process = runtime::ChildProcess::spawn(argv, po);
    save_state();
    if (!r.process.wait_ready(30)) {
      // The graph ends with the node's own exit code when it died (65: bad data, 78: config, ...).
      const auto code = r.process.wait(2);
      throw Error(code && *code != 0 ? static_cast<Exit>(*code) : Exit::unavailable,
                  "node '{}' did not report ready{}; its log ({}):\n{}", r.node->id,
                  code ? fmt::format(" (it exited with {})", *code) : std::string(), po.stderr_path,
                  runtime::read_file(po.stderr_path));
    }
    if (!o.quiet) log::info("{} ready (pid {}, stage {})", r.node->id, r.process.pid(), r.node->stage);
  };
  auto stop_all = [&](const char* why) {
    log::info("stopping the graph: {}", why);
    for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)  // upstream first: sources stop feeding
      if (!it->done) it->process.signal(SIGTERM);
    for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)
      if (!it->done) {
        const auto c = it->process.wait(5);
        it->exit_code = c ? *c : it->process.stop(0);
        it->done = true;
      }
  };

  int worst = 0;
  try {
    for (auto& r : nodes) start(r);
    const std::int64_t deadline = o.timeout_s > 0 ? runtime::now_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9) : 0;
    while (std::any_of(nodes.begin(), nodes.end(), [](const Running& r) { return !r.done; })) {
      if (g_signal != 0) {
        stop_all(g_signal == SIGINT ? "SIGINT" : "SIGTERM");
        break;
      }
      if (deadline != 0 && runtime::now_ns() > deadline) {
        stop_all("timeout");
        worst = std::max(worst, static_cast<int>(Exit::unavailable));
        break;
      }
      for (auto& r : nodes) {
        if (r.done) continue;
        const auto code = r.process.wait(0);
        if (!code) continue;
        if (*code != 0 && r.node->respawn == "on-failure" && r.restarts < 5) {
          const int backoff_ms = 250 << r.restarts;
          log::warn("{} exited with {}: respawn {} in {} ms", r.node->id, *code, r.restarts + 1, backoff_ms);
          std::this_thread::sleep_for(std::chrono::milliseconds(backoff_ms));
          ++r.restarts;
          start(r);
          continue;
        }
        r.done = true;
        r.exit_code = code;
        if (*code != 0) {
          log::error("{} exited with {}; its log: {}/{}.log", r.node->id, *code, o.work_dir, r.node->id);
          if (r.node->required) {
            worst = std::max(worst, *code);
            stop_all(("required node '" + r.node->id + "' failed").c_str());
          }
        } else if (!o.quiet) {
          log::info("{} ended cleanly", r.node->id);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (...) {
    stop_all("a node could not start");
    throw;
  }
  for (const auto& r : nodes)
    if (r.exit_code && *r.exit_code != 0 && r.node->required && g_signal == 0) worst = std::max(worst, *r.exit_code);
  roudi.stop();
  std::filesystem::remove(state);  // everything it names has ended
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return worst;
}

}  // namespace myoflow::pipeline
