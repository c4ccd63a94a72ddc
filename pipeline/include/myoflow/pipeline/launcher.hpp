#pragma once
// `myoflow launch <graph>`: check the graph, start RouDi if needed (and stop it at the end),
// start every node as a process — downstream first, each once the one it feeds is ready —
// supervise them (respawn on-failure nodes with back-off; a required node that cannot run
// stops the graph with its log shown), end when every node has exited (a stream's end of
// stream drains through the graph), and on SIGINT/SIGTERM stop the nodes upstream first,
// killing what does not stop in time. Nothing it started outlives it.

#include <string>
#include <vector>

#include "myoflow/pipeline/graph.hpp"

namespace myoflow::pipeline {

struct LaunchOptions {
  std::string bin_dir;    // where myoflow-<stage> live
  std::string work_dir;   // logs: <node>.log (stderr) and <node>.out (stdout)
  double timeout_s = 0;   // stop the graph after this long; 0 = no limit
  bool quiet = false;     // no per-node status lines
};

/// Runs the graph to its end. Returns the worst exit code of the required nodes (0 if all ended
/// cleanly). Throws Error(usage) for a graph that does not check, naming every problem.
int launch(const Graph& g, const LaunchOptions& o);

}  // namespace myoflow::pipeline
