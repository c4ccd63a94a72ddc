#include "myoflow/pipeline/launcher.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <thread>
#include <ctime>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/preflight.hpp"
#include "myoflow/pipeline/status.hpp"
#include "myoflow/pipeline/web_monitor.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/process.hpp"
#include "myoflow/runtime/roudi.hpp"
#include "myoflow/runtime/roudi_watch.hpp"
#include "myoflow/runtime/scheduling.hpp"
#include "myoflow/runtime/text.hpp"
#include "cpu_latency_hold.hpp"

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
std::string state_path(const Graph& g, const std::string& host) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "myoflow-launch";
  std::filesystem::create_directories(dir);
  std::string name = host.empty() ? g.name : g.name + "@" + host;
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
  pid_t launcher = 0;
  for (std::string what, id; ss >> what >> id;) {
    pid_t pid = 0;
    if (!(ss >> pid)) break;
    if (what == "launcher") {
      launcher = pid;
      if (pid != getpid() && is_ours(pid))
        throw Error(Exit::unavailable,
                    "this graph is already running: launcher pid {} (state file {}). Stop it first (kill {}; it stops "
                    "its nodes), or give this launch another graph name",
                    pid, path, pid);
      continue;
    }
    if (pid > 1 && is_ours(pid)) alive.emplace_back(what + " " + id, pid);
  }
  for (const auto& [what, pid] : alive) ::kill(pid, SIGTERM);
  for (const auto& [what, pid] : alive) {
    for (int i = 0; i < 100 && is_ours(pid); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (is_ours(pid)) ::kill(pid, SIGKILL);
    log::warn("removed {} (pid {}), left running by an earlier launch that did not stop cleanly", what, pid);
  }
  std::filesystem::remove(path);
  if (alive.empty())
    log::warn("removed the stale state file {} of an earlier launch{} that did not stop cleanly; none of its processes "
              "still ran",
              path, launcher > 0 ? fmt::format(" (launcher pid {})", launcher) : std::string());
  else
    std::this_thread::sleep_for(std::chrono::seconds(2));  // let RouDi notice its clients are gone
}

void write_state(const std::string& path, pid_t roudi, pid_t monitor,
                 const std::vector<std::pair<std::string, pid_t>>& nodes) {
  std::string text = fmt::format("launcher - {}\n", getpid());
  if (roudi > 0) text += fmt::format("roudi - {}\n", roudi);
  if (monitor > 0) text += fmt::format("monitor - {}\n", monitor);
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

double unix_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) / 1e9;
}

// The live view on stdout (status.hpp).
class View {
 public:
  View(const LaunchOptions& o, std::string graph, StatusBoard& board) : graph_(std::move(graph)), board_(board) {
    if (o.quiet)
      mode_ = StatusMode::quiet;
    else if (o.json)
      mode_ = StatusMode::json;
    else
      mode_ = isatty(STDOUT_FILENO) != 0 ? StatusMode::terminal : StatusMode::plain;
    period_ns_ = static_cast<std::int64_t>(1e9 * (o.status_period_s > 0 ? o.status_period_s
                                                                         : (mode_ == StatusMode::terminal ? 1.0 : 5.0)));
    next_ns_ = runtime::now_ns() + period_ns_;
  }
  void tick() {
    if (mode_ == StatusMode::quiet || runtime::now_ns() < next_ns_) return;
    next_ns_ += period_ns_ * (1 + (runtime::now_ns() - next_ns_) / period_ns_);
    draw();
  }
  void draw() {
    switch (mode_) {
      case StatusMode::quiet:
        return;
      case StatusMode::terminal: {
        const auto lines = board_.table();
        std::string out;
        if (drawn_ > 0) out += fmt::format("\x1b[{}F", drawn_);  // back to the table's first line
        for (const auto& l : lines) out += "\x1b[2K" + l + "\n";
        drawn_ = static_cast<int>(lines.size());
        fmt::print("{}", out);
        break;
      }
      case StatusMode::plain:
        for (const auto& n : board_.nodes()) fmt::print("{}\n", StatusBoard::plain_line(n));
        break;
      case StatusMode::json:
        for (const auto& n : board_.nodes()) fmt::print("{}\n", StatusBoard::json_line(graph_, n, unix_now()));
        break;
    }
    std::fflush(stdout);
  }
  /// Something else was printed (a log line on the same terminal): draw the table anew below it.
  void interrupted() noexcept { drawn_ = 0; }

 private:
  std::string graph_;
  StatusBoard& board_;
  StatusMode mode_ = StatusMode::plain;
  std::int64_t period_ns_ = 0, next_ns_ = 0;
  int drawn_ = 0;
};

void report(const PreflightResult& p, bool quiet) {
  if (!quiet)
    for (const auto& n : p.notes) log::info("preflight: {}", n);
  for (const auto& w : p.warnings) log::warn("preflight: {}", w);
  for (const auto& e : p.errors) log::error("preflight: {}", e);
}

// RouDi's discovery thread wakes every 100 ms. Asleep without a wake-up for 5 s (50 rounds) it is
// blocked on a mutex that a killed client left locked (roudi_watch.hpp). A live client holds one
// for microseconds, or for as long as it is kept off the CPU; kept off for 1.5 s, RouDi takes it
// for dead and its ports are gone anyway (docs/reliability.md).
constexpr double roudi_wedged_s = 5;

// RouDi declares a client dead that misses its keep-alives, and every client waits on RouDi to
// connect: under a CPU hog it must not be the process that waits. Its threads run by the time it
// is ready, so each is placed (SCHED_FIFO at settings.roudi_priority, else nice -10, else as is).
runtime::Roudi start_roudi(const std::vector<runtime::Mempool>& pools, const std::string& log_dir, const Graph& g) {
  runtime::Roudi roudi = runtime::Roudi::start(pools, log_dir, 10, g.shm_group);
  if (g.roudi_priority > 0) {
    runtime::Scheduling s;
    s.policy = runtime::Scheduling::Policy::fifo;
    s.priority = g.roudi_priority;
    s.nice = -10;
    const auto r = runtime::apply_scheduling(roudi.pid(), s);
    if (!r.warning.empty()) log::warn("RouDi (settings.roudi_priority={}): {}", g.roudi_priority, r.warning);
    if (!r.applied.empty()) log::debug("RouDi runs at {}", r.applied);
  }
  return roudi;
}

}  // namespace

std::string choose_host(const Graph& g, const std::string& wanted) {
  if (!g.multi_host()) {
    if (!wanted.empty())
      throw Error(Exit::usage, "--host {}: graph {} declares no settings.hosts; it runs on one host", wanted, g.file);
    return {};
  }
  std::string host = wanted;
  if (host.empty()) {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    host = name;
  }
  if (g.hosts.find(host) != g.hosts.end()) return host;
  std::string known;
  for (const auto& [name, h] : g.hosts) known += (known.empty() ? "" : ", ") + name;
  throw Error(Exit::usage, "graph {} runs on hosts {}; {} is not one of them: say which this is with --host <name>", g.file,
              known, wanted.empty() ? "this machine's hostname '" + host + "'" : "'" + host + "'");
}

int launch(const Graph& given, const LaunchOptions& o) {
  const CheckResult checked = checked_graph(given, o.bin_dir);
  const Graph g = substituted(given);  // ${data_dir} in the parameters, as checked
  const std::string host = choose_host(g, o.host);
  std::optional<WebOptions> web_options;  // a bad --web address is refused before anything starts
  if (!o.web.empty()) {
    web_options = parse_web_address(o.web);
    web_options->token = o.web_token;
  }
  std::filesystem::create_directories(o.work_dir);
  const std::string state = state_path(g, host);
  remove_stale(state);
  const bool roudi_up = runtime::roudi_running();
  if (!roudi_up) {
    if (const auto removed = remove_stale_iceoryx_files(); !removed.empty())
      log::warn("removed {} stale iceoryx socket/lock file(s) of killed processes from /tmp (e.g. {})", removed.size(),
                removed.front());
    if (const auto removed = remove_stale_roudi_files(); !removed.empty()) {
      std::string all;
      for (const auto& r : removed) all += (all.empty() ? "" : ", ") + r;
      log::warn("removed what a killed RouDi left (shared-memory segments, socket, locks): {}", all);
    }
  }
  const PreflightResult pre = preflight({&g, &checked, host, roudi_up});
  report(pre, o.quiet);
  if (!pre.ok())
    throw Error(Exit::unavailable, "preflight of graph {} failed ({} problem(s), each above); nothing was started", g.file,
                pre.errors.size());
  if (o.preflight_only) {
    fmt::print("{}: graph checks and preflight passes{}\n", g.file, host.empty() ? "" : " on host " + host);
    return 0;
  }
  // settings.log_dir: the nodes' logs (and RouDi's); their stdout stays in the work folder, from
  // which the caller prints it, and is copied beside the logs at the end.
  const std::string log_dir = g.log_dir.empty() ? o.work_dir : g.log_dir;
  std::filesystem::create_directories(log_dir);
  runtime::ensure_dds_config(runtime::DdsConfig::shm);  // inherited by every node: loopback only
  runtime::Roudi roudi;
  if (roudi_up) {
    log::info("using the RouDi already running");
    if (pre.external_max_chunk && std::getenv("MYOFLOW_IOX_MAX_CHUNK_BYTES") == nullptr)
      setenv("MYOFLOW_IOX_MAX_CHUNK_BYTES", std::to_string(*pre.external_max_chunk).c_str(), 1);
  } else {
    roudi = start_roudi(pre.pools, log_dir, g);
    log::info("started RouDi (log {})", roudi.log_path());
  }
  std::optional<CpuLatencyHold> cpu_latency;
  if (g.cpu_dma_latency_us >= 0) {
    cpu_latency.emplace(g.cpu_dma_latency_us);
    if (cpu_latency->held())
      log::info("holding /dev/cpu_dma_latency at {} µs while the graph runs", g.cpu_dma_latency_us);
    else
      log::warn("{}", cpu_latency->warning());
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::vector<const Node*> local;
  for (const Node* n : start_order(g, checked))
    if (n->host == host) local.push_back(n);
  StatusBoard board(g, local);
  View view(o, g.name, board);
  bool dds_stats = false;  // a node without iceoryx publishes its StageStats over DDS
  for (const Node* n : local)
    if (const Param* p = n->param("iox"); p != nullptr && (p->value == "false" || p->value == "0")) dds_stats = true;
  std::unique_ptr<WebMonitor> web;
  if (web_options) {
    web = std::make_unique<WebMonitor>(g, checked, local, log_dir, *web_options);
    log::info("web monitor: {}#token={} (the page is read-only; its \"adapt now\" needs the token: Authorization: "
              "Bearer {})", web->url(), web->token(), web->token());
  }
  const std::vector<WatchedTopic> watched = web ? web->watched() : std::vector<WatchedTopic>{};
  StatusMonitor monitor;
  auto start_monitor = [&] {
    if (o.quiet && !web) return;
    try {
      monitor = StatusMonitor::start(g.dds_domain, dds_stats, "stats", watched);
    } catch (const Error& e) {
      log::warn("no live view: {}", e.what());
    }
  };
  start_monitor();
  if (web) web->serve();  // after the fork (web_monitor.hpp)
  std::vector<Running> nodes;
  std::uint16_t next_id = 1;
  for (const Node* n : start_order(g, checked)) {  // stage ids are unique across all hosts of the graph
    const std::uint16_t id = next_id++;
    if (n->host == host) nodes.push_back({n, id, {}, 0, {}, false});
  }
  pid_t roudi_pid = roudi.pid();
  runtime::RoudiWatch roudi_watch(roudi_pid);  // a RouDi we started: one we cannot restart is not watched
  int roudi_restarts = 0;
  auto roudi_wedged = [&] {
    const double blocked = roudi_watch.blocked_s(runtime::now_ns());
    return blocked >= roudi_wedged_s ? std::optional<double>(blocked) : std::nullopt;
  };
  auto wedged_text = [](double blocked) {
    return fmt::format("is wedged: its discovery thread has been blocked for {:.1f} s, on a port's mutex that a killed "
                       "client left locked (iceoryx 2.0.3's are not robust), and no port connects or is removed any more",
                       blocked);
  };
  auto save_state = [&] {
    std::vector<std::pair<std::string, pid_t>> pids;
    for (const auto& r : nodes)
      if (r.process.pid() > 0) pids.emplace_back(r.node->id, r.process.pid());
    write_state(state, roudi_pid, monitor.pid(), pids);
  };
  std::set<const Node*> spawned;  // a node started again appends to its log, so why it died stays readable
  auto start = [&](Running& r) {
    std::vector<std::string> argv = {o.bin_dir + "/myoflow-" + r.node->stage, "name=" + r.node->id,
                                     "stage_id=" + std::to_string(r.stage_id),
                                     "dds_domain=" + std::to_string(g.dds_domain)};
    for (const auto& p : r.node->params) argv.push_back(p.key + "=" + p.value);
    runtime::ChildProcess::Options po;
    po.stderr_path = log_dir + "/" + r.node->id + ".log";
    po.stdout_path = o.work_dir + "/" + r.node->id + ".out";
    po.ready_pipe = true;
    po.append = !spawned.insert(r.node).second;
    r.process = runtime::ChildProcess::spawn(argv, po);
    if (auto* b = board.find(r.node->id)) {
      b->pid = r.process.pid();
      b->state = "starting";
      b->has_stats = false;
      b->restarts = r.restarts;
    }
    save_state();
    // In steps, watching RouDi: a node cannot register with a wedged RouDi, and would only time out.
    bool ready = false;
    for (int step = 0; step < 120 && !ready; ++step) {
      ready = r.process.wait_ready(0.25);
      if (ready || r.process.wait(0)) break;
      if (roudi_wedged()) {
        log::error("{} cannot register: RouDi (pid {}) no longer answers", r.node->id, roudi_pid);
        r.process.stop(0);
        return false;
      }
    }
    if (!ready) {
      // The graph ends with the node's own exit code when it died (65: bad data, 78: config, ...).
      const auto code = r.process.wait(2);
      throw Error(code && *code != 0 ? static_cast<Exit>(*code) : Exit::unavailable,
                  "node '{}' did not report ready{}; its log ({}):\n{}", r.node->id,
                  code ? fmt::format(" (it exited with {})", *code) : std::string(), po.stderr_path,
                  runtime::read_file(po.stderr_path));
    }
    if (auto* b = board.find(r.node->id); b != nullptr && b->state == "starting") b->state = "running";
    if (!o.quiet) log::info("{} ready (pid {}, stage {})", r.node->id, r.process.pid(), r.node->stage);
    view.interrupted();
    return true;
  };
  auto set_exit = [&](const Running& r) {
    if (auto* b = board.find(r.node->id); b != nullptr && r.exit_code) {
      b->exit_code = r.exit_code;
      b->state = *r.exit_code == 0 ? "exited" : "failed";
    }
  };
  // RouDi we started died or is wedged: iceoryx 2.0 clients never reconnect (and a new RouDi's
  // clients never meet the old ones), so every node still running is stopped and started again,
  // downstream first, against a new RouDi. A source starts its stream again. A wedged RouDi is
  // killed first: its own shutdown would wait for the blocked thread. Returns false after 3 times.
  auto restart_roudi = [&](const std::string& what) {
    log::error("RouDi (pid {}) {}; iceoryx 2.0 cannot reconnect its clients: restarting RouDi and every running node "
               "({} of 3)", roudi_pid, what, roudi_restarts + 1);
    view.interrupted();
    if (++roudi_restarts > 3) return false;
    roudi.kill();
    for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)
      if (!it->done) it->process.signal(SIGTERM);
    for (auto& r : nodes)
      if (!r.done && !r.process.wait(5)) r.process.stop(0);
    monitor.stop();
    if (const auto removed = remove_stale_iceoryx_files(); !removed.empty())
      log::warn("removed {} iceoryx socket/lock file(s) the stopped nodes left in /tmp", removed.size());
    roudi = start_roudi(pre.pools, log_dir, g);
    roudi_pid = roudi.pid();
    roudi_watch = runtime::RoudiWatch(roudi_pid);
    log::info("started a new RouDi (pid {}, log {})", roudi_pid, roudi.log_path());
    start_monitor();
    for (auto& r : nodes)
      if (!r.done) {
        ++r.restarts;
        if (!start(r)) return false;
      }
    return true;
  };
  auto stop_all = [&](const char* why) {
    log::info("stopping the graph: {}", why);
    view.interrupted();
    for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)  // upstream first: sources stop feeding
      if (!it->done) it->process.signal(SIGTERM);
    for (auto it = nodes.rbegin(); it != nodes.rend(); ++it)
      if (!it->done) {
        const auto c = it->process.wait(5);
        it->exit_code = c ? *c : it->process.stop(0);
        it->done = true;
        set_exit(*it);
      }
  };

  auto take = [&](const Polled& polled) {
    for (const auto& st : polled.stats) board.update(st);
    if (web) web->update(polled, board);
  };

  int worst = 0;
  std::int64_t next_watch_ns = 0;
  try {
    for (auto& r : nodes)
      if (!start(r)) throw Error(Exit::unavailable, "RouDi stopped working while the graph started (see above)");
    const std::int64_t deadline = o.timeout_s > 0 ? runtime::now_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9) : 0;
    // Once every required node has ended, the others get optional_grace_s to finish (adapt's
    // last adaptation); one that cannot end (respawned after its inputs' end of stream went by)
    // is then stopped rather than holding the graph for ever.
    std::int64_t optional_deadline = 0;
    while (std::any_of(nodes.begin(), nodes.end(), [](const Running& r) { return !r.done; })) {
      if (optional_deadline == 0 && std::all_of(nodes.begin(), nodes.end(), [](const Running& r) {
            return r.done || !r.node->required;
          })) {
        optional_deadline = runtime::now_ns() + static_cast<std::int64_t>(o.optional_grace_s * 1e9);
        std::string left;
        for (const auto& r : nodes)
          if (!r.done) left += (left.empty() ? "" : ", ") + r.node->id;
        log::info("every required node has ended; waiting up to {:.0f} s for {} (not required)", o.optional_grace_s, left);
      }
      if (optional_deadline != 0 && runtime::now_ns() > optional_deadline) {
        stop_all("the required nodes ended and the optional ones did not within optional_grace_s");
        break;
      }
      take(monitor.poll());
      view.tick();
      if (g_signal != 0) {
        stop_all(g_signal == SIGINT ? "SIGINT" : "SIGTERM");
        break;
      }
      if (deadline != 0 && runtime::now_ns() > deadline) {
        stop_all("timeout");
        worst = std::max(worst, static_cast<int>(Exit::unavailable));
        break;
      }
      if (roudi_pid > 0) {
        std::string what;
        if (const auto died = roudi.exited())
          what = fmt::format("died ({})", *died > 128 ? fmt::format("killed by signal {}", *died - 128)
                                                      : fmt::format("exit code {}", *died));
        else if (const std::int64_t now = runtime::now_ns(); now >= next_watch_ns) {
          next_watch_ns = now + 250'000'000;
          if (const auto blocked = roudi_wedged()) what = wedged_text(*blocked);
        }
        if (!what.empty()) {
          if (!restart_roudi(what)) {
            stop_all("RouDi died or stopped working a fourth time");
            worst = std::max(worst, static_cast<int>(Exit::tempfail));
            break;
          }
          continue;
        }
      }
      for (auto& r : nodes) {
        if (r.done) continue;
        const auto code = r.process.wait(0);
        if (!code) continue;
        // 75: the node's RouDi went away (an external one: ours is handled above). It asks to be
        // started again, whatever its respawn policy; it then waits roudi_wait_s for a RouDi.
        const bool tempfail = *code == static_cast<int>(Exit::tempfail);
        if (*code != 0 && (r.node->respawn == "on-failure" || tempfail) && r.restarts < 5) {
          const int backoff_ms = 250 << r.restarts;
          log::warn("{} exited with {}{}: respawn {} in {} ms", r.node->id, *code,
                    tempfail ? " (its RouDi went away)" : "", r.restarts + 1, backoff_ms);
          if (auto* b = board.find(r.node->id)) b->state = "respawning";
          std::this_thread::sleep_for(std::chrono::milliseconds(backoff_ms));
          ++r.restarts;
          if (!start(r) && !restart_roudi(wedged_text(roudi_wedged().value_or(roudi_wedged_s)))) {
            stop_all("RouDi died or stopped working a fourth time");
            worst = std::max(worst, static_cast<int>(Exit::tempfail));
            break;
          }
          continue;
        }
        r.done = true;
        r.exit_code = code;
        set_exit(r);
        view.interrupted();
        if (*code != 0) {
          log::error("{} exited with {}; its log: {}/{}.log", r.node->id, *code, log_dir, r.node->id);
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
    monitor.stop();
    throw;
  }
  take(monitor.poll());
  monitor.stop();  // before RouDi: it would SIGTERM the monitor, and wait for it
  if (web) web->finish(board);  // the final state, then no more streams
  view.draw();     // the final state of every node
  for (const auto& r : nodes)
    if (r.exit_code && *r.exit_code != 0 && r.node->required && g_signal == 0) worst = std::max(worst, *r.exit_code);
  if (o.json)  // what each node printed (the sink's report), as JSON too: stdout stays one object per line
    for (const auto& r : nodes) {
      const std::string out = o.work_dir + "/" + r.node->id + ".out";
      if (std::filesystem::exists(out))
        fmt::print("{{\"event\":\"output\",\"graph\":{},\"node\":{},\"exit_code\":{},\"text\":{}}}\n",
                   runtime::json_quote(g.name), runtime::json_quote(r.node->id), r.exit_code ? std::to_string(*r.exit_code) : "null",
                   runtime::json_quote(runtime::read_file(out)));
    }
  std::fflush(stdout);
  if (std::filesystem::path(log_dir) != std::filesystem::path(o.work_dir)) {
    std::error_code ec;
    for (const auto& r : nodes) {
      const std::string out = o.work_dir + "/" + r.node->id + ".out";
      if (std::filesystem::exists(out, ec))
        std::filesystem::copy_file(out, log_dir + "/" + r.node->id + ".out",
                                   std::filesystem::copy_options::overwrite_existing, ec);
    }
    if (!o.quiet) log::info("the nodes' logs are in {} (settings.log_dir)", log_dir);
  }
  roudi.stop();
  std::filesystem::remove(state);  // everything it names has ended
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return worst;
}

}  // namespace myoflow::pipeline
