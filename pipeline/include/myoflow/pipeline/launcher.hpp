#pragma once
// `myoflow launch <graph>`: check the graph, start RouDi if needed (and stop it at the end),
// start every node as a process — downstream first, each once the one it feeds is ready —
// supervise them (respawn on-failure nodes with back-off; a required node that cannot run
// stops the graph with its log shown), end when every node has exited (a stream's end of
// stream drains through the graph), and on SIGINT/SIGTERM stop the nodes upstream first,
// killing what does not stop in time. Nothing it started outlives it. If the RouDi it started
// dies, it starts a new one and every node still running again (iceoryx 2.0 clients cannot
// reconnect), up to 3 times; then it stops the graph with Exit::tempfail (75). A node that
// exits with 75 by itself (an external RouDi went away) is respawned whatever its policy.
//
// Before it starts anything it runs the preflight (preflight.hpp): RouDi's pools against the
// graph, /dev/shm space, the DDS configuration in effect; and it stops what an earlier launch
// of the same graph that was killed left running, saying so. While the graph runs it shows the
// live view of status.hpp (terminal table, plain lines, JSON lines, or nothing with quiet), and
// with `web` the web monitor (web_monitor.hpp) beside it.
// On a graph of several hosts (settings.hosts) it runs the nodes of one host: `host`.

#include <string>
#include <vector>

#include "myoflow/pipeline/graph.hpp"

namespace myoflow::pipeline {

struct LaunchOptions {
  std::string bin_dir;    // where myoflow-<stage> live
  std::string work_dir;   // logs: <node>.log (stderr) and <node>.out (stdout)
  double timeout_s = 0;   // stop the graph after this long; 0 = no limit
  double optional_grace_s = 120;  // once the required nodes have ended, how long the others may run on
  bool quiet = false;     // no per-node status lines, no live view
  bool json = false;      // the live view as one JSON object per node per period on stdout
  double status_period_s = 0;  // live view period; 0 = 1 s on a terminal, 5 s otherwise
  bool preflight_only = false; // check and preflight, print what was found, start nothing
  std::string host;       // multi-host graph: which host of settings.hosts this is ("" = gethostname)
  std::string web;        // serve the web monitor (web_monitor.hpp) on this ADDR:PORT; "" = none
  std::string web_token;  // its actions' token; "" = a fresh random one, printed at start
};

/// The host of g that this launch runs ("" for a one-host graph). Throws Error(usage) if g has
/// hosts and `wanted` (or, if empty, this machine's hostname) is not one of them.
std::string choose_host(const Graph& g, const std::string& wanted);

/// Runs the graph to its end. Returns the worst exit code of the required nodes (0 if all ended
/// cleanly). Throws Error(usage) for a graph that does not check, naming every problem.
int launch(const Graph& g, const LaunchOptions& o);

}  // namespace myoflow::pipeline
