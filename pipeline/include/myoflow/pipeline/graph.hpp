#pragma once
// A pipeline graph, as a YAML file names it (docs/graphs.md):
//
//   graph: demo
//   settings: { roudi: auto, dds_domain: 0, log_dir: /var/log/myoflow/demo, data_dir: /srv/emg }
//   # shm_group: myoflow   -- only this group's members may reach RouDi and map its segments
//   nodes:
//     - id: ingest
//       stage: ingest                      # the process myoflow-ingest
//       params: { source: "bundled:?split=test", out: raw, pace: x10 }
//     - id: filter
//       stage: filter
//       params: { in: raw, out: filtered }
//       respawn: on-failure                # never (default) | on-failure
//       required: true                     # default true
//       host: armband                      # optional: which host of settings.hosts runs it
//
// Edges are not written: a node's input port consumes the topic its parameter names, which some
// other node's output port produces. Every value keeps the line and column it came from, so each
// message names its place. Loading checks only the file's shape; check.hpp checks the graph.
//
// A parameter value may name the graph's data folder as ${data_dir} (settings.data_dir); the
// text is kept as written here and substituted where it is used (check_graph, launch), after
// the command-line overrides, which may set settings.data_dir themselves.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace myoflow::pipeline {

struct Place {
  std::string file;
  int line = 0;    // 1-based
  int column = 0;  // 1-based
};

struct Param {
  std::string key, value;
  Place place;
};

struct Node {
  std::string id;
  std::string stage;
  std::vector<Param> params;
  std::string respawn = "never";
  bool required = true;
  std::string host;  // "" = the host that launches the graph; else a key of Graph::hosts
  Place place;       // of the node's entry
  const Param* param(const std::string& key) const noexcept;
};

struct Graph {
  std::string name;
  std::string file;
  std::string roudi = "auto";  // auto: start one unless running; external: must be running
  std::uint32_t dds_domain = 0;
  std::string shm_group;  // settings.shm_group: the group RouDi runs under and that alone may use it; "" = none
  int roudi_priority = 20;      // settings.roudi_priority: SCHED_FIFO priority of a RouDi we start; 0 = as started
  int cpu_dma_latency_us = -1;  // settings.cpu_dma_latency_us: held on /dev/cpu_dma_latency while it runs; -1 = not
  struct Host {
    std::string address;  // how the other hosts reach it (IPv4 address or DNS name)
    Place place;
  };
  std::map<std::string, Host> hosts;  // settings.hosts: name -> address; empty = a one-host graph
  std::string log_dir;   // settings.log_dir: where the launcher writes the node logs; "" = its work folder
  std::string data_dir;  // settings.data_dir: the folder parameters name as ${data_dir}; "" = none
  Place log_dir_place, data_dir_place;  // where each was set (the file, or "command line")
  std::vector<Node> nodes;
  bool multi_host() const noexcept { return !hosts.empty(); }
};

/// Reads a graph file. Throws Error(Exit::usage) naming file:line:column for a YAML syntax
/// error, an unknown key, a missing id or stage, or a value of the wrong kind.
Graph load_graph(const std::string& path);

/// Applies `node.key=value` overrides (from the command line) on top of the file's parameters;
/// `settings.<key>=value` sets a graph-wide setting instead (roudi, dds_domain, log_dir,
/// data_dir, roudi_priority, cpu_dma_latency_us). Throws Error(usage) for a word not of that form, an unknown node or setting.
void apply_overrides(Graph& g, const std::vector<std::string>& overrides);

/// `value` with every ${data_dir} replaced by `data_dir`. Any other ${...}, or ${data_dir} while
/// data_dir is empty, is a problem: it is described in `problem` and the value comes back as is.
std::string substitute(const std::string& value, const std::string& data_dir, std::string& problem);

/// g with substitute() applied to every node parameter. Throws Error(usage) naming the place of
/// the first problem (check_graph reports them all as diagnostics instead).
Graph substituted(const Graph& g);

}  // namespace myoflow::pipeline
