#pragma once
// Node: the lifecycle every stage process shares.
//
//   parse `key=value` parameters  ->  place (sched.*: class, nice, CPUs)  ->  connect (RouDi / DDS)
//   ->  ports  ->  ready()
//   ->  loop { wait(); take inputs; publish outputs }  until stop() or SIGINT/SIGTERM
//   ->  ports, then the transport, torn down in reverse order.
//
// Every node also publishes StageStats once a second (topic `stats`; stats= turns it off),
// counts seq gaps on each input, and stamps its trace entry on each output. SIGINT and SIGTERM
// are taken by a dedicated thread (never in a handler), which stops the loop and wakes wait().
// wait() also notices, within half a second, that the RouDi this node registered with died or
// was replaced (iceoryx 2.0 cannot reconnect): it logs so, stops the loop, and the process exits
// with Exit::tempfail (75) so that its supervisor starts it again against the new RouDi.
// A stage's main is a call to run_stage().

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/params.hpp"
#include "myoflow/runtime/scheduling.hpp"
#include "myoflow/runtime/transport.hpp"

namespace myoflow::runtime {

/// Parameters every node has, in addition to its stage's own (and the sched.* ones of
/// scheduling_params()).
std::vector<ParamSpec> node_params(std::string_view stage);

class Node {
 public:
  /// Throws Error: bad parameters (usage), RouDi or DDS unavailable (unavailable).
  Node(std::string_view stage, const std::vector<ParamSpec>& stage_specs, const std::vector<std::string>& words);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const Params& params() const noexcept { return params_; }
  const std::string& name() const noexcept { return name_; }
  std::uint16_t stage_id() const noexcept { return stage_id_; }
  Transport& transport() noexcept { return transport_; }

  /// A port configured by the parameters of `port` (see port_params()).
  template <msg::Topic T> Publisher<T> publisher(std::string_view port) {
    return transport_.publisher<T>(params_.port(port), stage_id_, &compute_);
  }
  template <msg::Topic T> Subscriber<T> subscriber(std::string_view port) {
    return transport_.subscriber<T>(params_.port(port));
  }

  /// Tells whoever started us that every port exists: a log line, and "ready\n" on the file
  /// descriptor in MYOFLOW_READY_FD if that is set (the launcher's pipe).
  void ready();
  /// Waits until pub has a subscriber (or timeout_s passes, or we are stopped); false if none.
  template <msg::Topic T> bool await_subscribers(const Publisher<T>& pub, double timeout_s) {
    return await([&] { return pub.has_subscribers(); }, timeout_s);
  }
  /// For a stage with wait_for_subscribers_param(): waits that long for a subscriber on its
  /// output `out` (not at all for 0) and warns if none came.
  template <msg::Topic T> void wait_for_subscribers(const Publisher<T>& out) {
    const double w = params_.real("wait_for_subscribers_s");
    if (w > 0 && !await_subscribers(out, w)) warn_no_subscriber(w);
  }
  /// Nanoseconds since this node was constructed (StageStats.uptime_ns).
  std::int64_t uptime_ns() const noexcept;
  bool running() const noexcept { return !stop_.load(std::memory_order_relaxed); }
  /// Ends the loop (end of stream, or a fatal input error); thread-safe.
  void stop() noexcept;
  /// Waits up to timeout_ns for input; publishes StageStats when one is due.
  void wait(std::int64_t timeout_ns = 100'000'000);
  /// Ends this stage's stream on `out`, then stops the loop. A stage that waits for a subscriber
  /// before it starts (`wait_for_subscribers_s`) first waits as long for one if none is connected:
  /// a marker published to no one is lost, and a subscriber respawned meanwhile would wait for it
  /// for ever. Then a chunk is loaned (asked for again
  /// for up to a second, since a full pool frees as subscribers release chunks), `fill(T&)`
  /// writes the marker's payload (its header is `fill`'s to continue), the end-of-stream flag is
  /// set and it is published. Without a chunk the marker is lost and logged, and the stage still
  /// ends: downstream then ends by its own timeout rather than wait for a stream that is over.
  /// Returns whether the marker went out.
  template <msg::Topic T, class Fill> bool end_stream(Publisher<T>& out, Fill&& fill) {
    if (!out.has_subscribers()) await_end_subscriber([&] { return out.has_subscribers(); });
    Loan<T> m = out.loan();
    for (int i = 0; !m && i < 100 && running(); ++i) {
      wait(10'000'000);
      m = out.loan();
    }
    const bool sent = static_cast<bool>(m);
    if (sent) {
      fill(*m);
      msg::mark_end_of_stream(m->hdr);
      std::move(m).publish();
    } else {
      end_marker_lost();
    }
    stop();
    return sent;
  }
  /// The RouDi we registered with is gone: the loop was stopped and run_stage exits with 75.
  bool roudi_lost() const noexcept { return roudi_lost_; }

 private:
  struct SignalMask {  // blocks SIGINT/SIGTERM before any thread (ours, iceoryx's, Cyclone's) exists
    SignalMask();
  };
  void publish_stats(std::uint32_t state);
  void end_marker_lost();
  void await_end_subscriber(const std::function<bool()>& connected);
  bool await(const std::function<bool()>& condition, double timeout_s);
  void warn_no_subscriber(double waited_s) const;

  Params params_;
  std::string name_;
  std::uint16_t stage_id_ = 0;
  SignalMask mask_;
  SchedulingResult placed_;  // sched.* applied before any thread exists: every thread inherits it
  Transport transport_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> closing_{false};
  std::thread signal_thread_;
  LatencyHistogram compute_;
  Publisher<msg::StageStats> stats_;
  bool stats_on_ = false;
  std::string stats_topic_;
  std::int64_t start_ns_ = 0;
  std::int64_t next_stats_ns_ = 0;
  std::int64_t next_roudi_check_ns_ = 0;
  bool roudi_lost_ = false;
};

/// A stage's main(): `--help` prints the parameters; errors become a log line and an Exit code.
int run_stage(int argc, char** argv, std::string_view stage, std::string_view summary,
              const std::vector<ParamSpec>& specs, const std::function<void(Node&)>& body);

}  // namespace myoflow::runtime
