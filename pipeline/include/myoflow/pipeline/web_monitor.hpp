#pragma once
// The live web view of a running graph (`myoflow launch --web`, `myoflow demo --web`,
// `myoflow monitor`): one page over HTTP, fed by Server-Sent Events from what the terminal view
// reads (the StatusBoard) and from the topics StatusMonitor watches for it: the Predictions
// (gesture, confidence, model version, per-session accuracy where the stream carries labels, the
// trace of every stage and hop) and the adapt stage's LoopEvents.
//
//   GET  /               the page; /monitor.js, /monitor.css, /uplot.js, /uplot.css with it
//   GET  /api/graph      nodes and edges as the graph defines them (JSON)
//   GET  /api/state      the latest status snapshot (JSON)
//   GET  /api/stream     Server-Sent Events: "graph" and the history so far at connect, then
//                        "status" once a second, "prediction" up to 10 times a second, "loop" per
//                        event, and "end" when the graph has ended
//   POST /api/adapt-now  asks every adapt node for an adaptation (writes <store>/adapt.now);
//                        needs "Authorization: Bearer <token>"
//
// Read-only but for that one action. Binds to 127.0.0.1 unless told otherwise; on a loopback
// address it refuses a request whose Host header names another host (a page elsewhere that
// rebinds its DNS name to 127.0.0.1). Errors are 4xx with a JSON reason. It never stalls the
// graph: the launcher hands it copies (update()), and each client is served from those by a
// thread of its own, at most max_clients streams at once.

#include <memory>
#include <string>
#include <vector>

#include "myoflow/pipeline/check.hpp"
#include "myoflow/pipeline/graph.hpp"
#include "myoflow/pipeline/status.hpp"

namespace myoflow::pipeline {

struct WebOptions {
  std::string address = "127.0.0.1";
  int port = 8765;     // 0: any free port (url() says which)
  std::string token;   // "" = a fresh random one (token() says which)
  int max_clients = 4; // concurrent /api/stream connections; more get 503
};

/// "ADDR:PORT", "ADDR", ":PORT" or "PORT" (an IPv6 address in brackets). Throws Error(usage).
WebOptions parse_web_address(const std::string& text);

class WebMonitor {
 public:
  /// Binds; serve() starts answering. `local` are the nodes this process runs (a multi-host
  /// graph: this host's); log_dir holds their <node>.log. Throws Error(unavailable) naming the
  /// address if it cannot bind.
  WebMonitor(const Graph& g, const CheckResult& checked, const std::vector<const Node*>& local, std::string log_dir,
             WebOptions o);
  /// Serves on threads of its own. Call it after StatusMonitor::start(): that forks, and a child
  /// forked from a process with threads can inherit a lock one of them held (under ASan, the
  /// child's iceoryx keep-alive stalled and RouDi dropped it).
  void serve();
  ~WebMonitor();
  WebMonitor(const WebMonitor&) = delete;
  WebMonitor& operator=(const WebMonitor&) = delete;

  std::string url() const;            // http://127.0.0.1:8765/
  const std::string& token() const;
  /// The topics the StatusMonitor should read for it (every Prediction and LoopEvent topic).
  const std::vector<WatchedTopic>& watched() const;

  /// What the StatusMonitor forwarded (after board.update() took the stats) and the board's
  /// state. Call it every loop turn; a status snapshot goes out once a second.
  void update(const Polled& p, const StatusBoard& board);
  /// The board's final state to every page, then "end" (the page keeps what it shows) and stop().
  void finish(const StatusBoard& board);
  /// Ends every stream and stops serving (also on destruction).
  void stop();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace myoflow::pipeline

namespace myoflow::pipeline {

/// `myoflow monitor <graph>`: the web monitor for a graph some launcher already runs on this
/// host. It reads the graph's topics as any subscriber does (RouDi must run), so it knows a node
/// from its StageStats only: no restarts, no exit codes. Serves until SIGINT or SIGTERM, or until
/// timeout_s (> 0). log_dir, if given (else settings.log_dir), is where <node>.log is.
struct AttachOptions {
  std::string bin_dir;  // where myoflow-<stage> live (to check the graph)
  std::string web = "127.0.0.1:8765";
  std::string web_token;
  std::string log_dir;
  std::string host;     // multi-host graph: this host
  double timeout_s = 0;
};
int attach_web_monitor(const Graph& g, const AttachOptions& o);

}  // namespace myoflow::pipeline
