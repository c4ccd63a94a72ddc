#pragma once
// The live view of `myoflow launch`: one line per node with its state, rate, drops and gaps,
// compute latency p50/p99, CPU share and restarts, built from the StageStats every node publishes once a
// second (topic `stats`) and from what the launcher knows (started, ready, restarts, exit code).
//
//   terminal:   a table redrawn in place every second (stdout is a tty)
//   plain:      one `status <node> key=value ...` line per node every few seconds (stdout not a tty)
//   json:       one JSON object per node per period on stdout (fields: docs/operating.md)
//   quiet:      nothing periodic
//
// StatusMonitor is a forked child process that subscribes to the StageStats topic (and, for the
// web monitor, to the watched Prediction and LoopEvent topics) and passes each sample up a pipe: the iceoryx runtime of a process lives until that process exits, and
// RouDi sends SIGTERM to (and waits for) every registered process when it stops, so the launcher
// itself must never register with RouDi.

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "myoflow/pipeline/graph.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::pipeline {

enum class StatusMode { quiet, terminal, plain, json };

/// What the view shows of one node.
struct NodeStatus {
  std::string id, stage, host;
  std::string state = "waiting";  // waiting, starting, running, draining, stopped, respawning, exited, failed
  pid_t pid = -1;
  int restarts = 0;
  std::optional<int> exit_code;
  // From its latest StageStats (has_stats: one arrived from the current pid).
  bool has_stats = false;
  double uptime_s = 0;
  double rate_hz = 0;           // messages/s on its main port over the last interval
  std::uint64_t messages = 0;   // on its main port (first output; an input for a node without outputs)
  std::uint64_t dropped = 0;    // over all its ports
  std::uint64_t gaps = 0;       // over its inputs
  std::int64_t p50_ns = 0, p99_ns = 0, max_ns = 0;  // compute time over the last interval
  std::uint64_t compute_count = 0;
  double cpu_share = 0;  // CPU time over wall time in the last interval (1 = one core), all its threads
  struct Port {
    std::string topic;
    bool input = false, shared_memory = false, loaned = false;
    std::uint64_t messages = 0, dropped = 0, gaps = 0;
  };
  std::vector<Port> ports;
};

class StatusBoard {
 public:
  StatusBoard(const Graph& g, const std::vector<const Node*>& local);

  NodeStatus* find(const std::string& id);
  std::vector<NodeStatus>& nodes() noexcept { return nodes_; }
  const std::vector<NodeStatus>& nodes() const noexcept { return nodes_; }
  /// Takes one StageStats sample; ignores a node not in the board and a sample of an old pid.
  void update(const msg::StageStats& s, const std::string& stats_topic = "stats");

  /// The lines of the terminal table (a header first).
  std::vector<std::string> table() const;
  /// One plain line for a node: "status ingest state=running rate=100.0/s ...".
  static std::string plain_line(const NodeStatus& n);
  /// One JSON object (one line) for a node.
  static std::string json_line(const std::string& graph, const NodeStatus& n, double unix_time_s);

 private:
  std::vector<NodeStatus> nodes_;
  struct Last {
    pid_t pid = -1;
    double uptime_s = 0;
    std::uint64_t messages = 0;
    std::int64_t cpu_ns = 0;
  };
  std::vector<Last> last_;
};

/// A topic the monitor reads beside StageStats: type "Prediction" or "LoopEvent", over the
/// transport its producer uses ("iox" or "dds").
struct WatchedTopic {
  std::string topic, type, transport;
};

/// What the monitor forwarded since the last poll.
struct Polled {
  std::vector<msg::StageStats> stats;
  std::vector<std::pair<std::size_t, msg::Prediction>> predictions;  // index into the watched topics
  std::vector<msg::LoopEvent> events;
};

/// The child process that reads StageStats (see above). Stopped and reaped on destruction. It
/// reads like any subscriber, on drop-oldest queues: it can miss samples, never stall a node.
class StatusMonitor {
 public:
  /// Forks; the child connects to the running RouDi (and DDS if dds_too) and forwards samples.
  static StatusMonitor start(std::uint32_t dds_domain, bool dds_too, const std::string& stats_topic = "stats",
                             const std::vector<WatchedTopic>& watched = {});
  StatusMonitor() = default;
  StatusMonitor(StatusMonitor&& o) noexcept;
  StatusMonitor& operator=(StatusMonitor&& o) noexcept;
  StatusMonitor(const StatusMonitor&) = delete;
  StatusMonitor& operator=(const StatusMonitor&) = delete;
  ~StatusMonitor() { stop(); }

  pid_t pid() const noexcept { return pid_; }
  /// Every sample that arrived since the last call; never blocks.
  Polled poll();
  /// SIGTERM, wait up to 3 s, then SIGKILL; reaps.
  void stop() noexcept;

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string carry_;
};

}  // namespace myoflow::pipeline
