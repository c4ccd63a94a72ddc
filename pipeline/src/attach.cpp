// `myoflow monitor` (web_monitor.hpp): the web monitor beside a graph another launcher runs.

#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

#include "myoflow/pipeline/launcher.hpp"
#include "myoflow/pipeline/web_monitor.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/dds_config.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/roudi.hpp"

namespace myoflow::pipeline {


namespace {
std::atomic<int> g_stop{0};
void on_stop(int sig) { g_stop = sig; }
}  // namespace

int attach_web_monitor(const Graph& given, const AttachOptions& o) {
  const CheckResult checked = checked_graph(given, o.bin_dir);
  const Graph g = substituted(given);
  const std::string host = choose_host(g, o.host);
  if (!runtime::roudi_running())
    throw Error(Exit::unavailable, "no RouDi runs on this host: start the graph first (myoflow launch {})", g.file);
  runtime::ensure_dds_config(runtime::DdsConfig::shm);  // loopback only, as the nodes
  std::vector<const Node*> local;
  bool dds_stats = false;
  for (const Node& n : g.nodes)
    if (n.host == host) {
      local.push_back(&n);
      if (const Param* p = n.param("iox"); p != nullptr && (p->value == "false" || p->value == "0")) dds_stats = true;
    }
  StatusBoard board(g, local);
  WebOptions wo = parse_web_address(o.web);
  wo.token = o.web_token;
  WebMonitor web(g, checked, local, o.log_dir.empty() ? g.log_dir : o.log_dir, wo);
  StatusMonitor monitor = StatusMonitor::start(g.dds_domain, dds_stats, "stats", web.watched());
  web.serve();  // after the fork (web_monitor.hpp)
  log::info("web monitor of graph {}: {}#token={} (the page is read-only; its \"adapt now\" needs the token: "
            "Authorization: Bearer {}); Ctrl-C ends it", g.name, web.url(), web.token(), web.token());
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  const std::int64_t deadline = o.timeout_s > 0 ? runtime::now_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9) : 0;
  while (g_stop == 0 && (deadline == 0 || runtime::now_ns() < deadline)) {
    const Polled p = monitor.poll();
    for (const auto& st : p.stats) board.update(st);
    web.update(p, board);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  monitor.stop();
  web.finish(board);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return 0;
}

}  // namespace myoflow::pipeline
