#include "myoflow/runtime/node.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/scheduling.hpp"
#include "myoflow/runtime/trace.hpp"

namespace myoflow::runtime {
namespace {

constexpr int quit_signal = SIGUSR2;  // how ~Node ends the signal thread

sigset_t stop_signals() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, quit_signal);
  return s;
}

template <std::size_t N> void copy_name(char (&dst)[N], std::string_view src) {
  const std::size_t n = std::min(src.size(), N - 1);
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

// Logging is configured first, so that placing and connecting already log under the node's name.
// Then the scheduling, before the transport starts its threads, so that they inherit it.
SchedulingResult place(const Params& p, const std::string& name) {
  log::set_source(name);
  log::set_level(log::parse_level(p.str("log")));
  log::set_format(log::parse_format(p.str("log_format")));
  SchedulingResult r = apply_scheduling(0, scheduling_from(p));
  if (!r.warning.empty()) log::warn("scheduling: {}", r.warning);
  return r;
}

Transport::Options transport_options(const Params& p, const std::string& name) {
  Transport::Options o;
  o.runtime_name = fmt::format("myoflow_{}_{}", name, getpid());  // unique even across respawns
  o.iox = p.flag("iox");
  o.dds_domain = static_cast<std::uint32_t>(p.integer("dds_domain"));  // its spec holds it to 0..230
  o.roudi_wait_s = p.real("roudi_wait_s");
  return o;
}

std::vector<ParamSpec> all_specs(std::string_view stage, const std::vector<ParamSpec>& stage_specs) {
  auto specs = node_params(stage);
  const auto sched = scheduling_params();
  specs.insert(specs.end(), sched.begin(), sched.end());
  specs.insert(specs.end(), stage_specs.begin(), stage_specs.end());
  return specs;
}

}  // namespace

std::vector<ParamSpec> node_params(std::string_view stage) {
  return {
      {"name", std::string(stage), "node id in the graph: log lines, StageStats, iceoryx runtime name"},
      ParamSpec::integer("stage_id", 1, Range::closed(1, 65535), "number of this node in traces, unique in the graph"),
      ParamSpec::flag("iox", true, "connect to RouDi (iceoryx); false for a node that uses only DDS over the network"),
      // Cyclone derives UDP ports from the domain id; 230 is the highest its port mapping allows.
      ParamSpec::integer("dds_domain", 0, Range::closed(0, 230), "Cyclone DDS domain id"),
      ParamSpec::real("roudi_wait_s", 10, Range::at_least(0), "seconds to wait for RouDi before exiting with code 69"),
      {"stats", "stats", "topic for StageStats once a second; empty: none"},
      ParamSpec::choice("log", "info",
                        {{"error", "errors only"}, {"warn", "and warnings"}, {"info", "and progress"}, {"debug", "everything"}},
                        "log level"),
      ParamSpec::choice("log_format", "text",
                        {{"text", "one readable line per message"}, {"json", "one JSON object per line"}}, "log format"),
  };
}

Node::SignalMask::SignalMask() {
  const sigset_t s = stop_signals();
  pthread_sigmask(SIG_BLOCK, &s, nullptr);
}

Node::Node(std::string_view stage, const std::vector<ParamSpec>& stage_specs, const std::vector<std::string>& words)
    : params_(Params::parse(all_specs(stage, stage_specs), words)),
      name_(params_.str("name")),
      stage_id_(static_cast<std::uint16_t>(params_.integer("stage_id"))),  // its spec holds it to 1..65535
      mask_(),
      placed_(place(params_, name_)),
      transport_(transport_options(params_, name_)) {
  signal_thread_ = std::thread([this] {
    const sigset_t s = stop_signals();
    for (;;) {
      int sig = 0;
      if (sigwait(&s, &sig) != 0) continue;
      if (closing_.load()) return;
      if (sig == quit_signal) continue;
      log::info("{} received: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
      stop();
      transport_.unblock();
    }
  });
  stats_topic_ = params_.str("stats");
  if (!stats_topic_.empty()) {
    PortConfig c;
    c.topic = stats_topic_;
    c.backend = transport_.has_iox() ? Backend::iox : Backend::dds;
    c.depth = 16;
    c.history = 1;  // a monitor that starts later still learns who is there
    stats_ = transport_.publisher<msg::StageStats>(c, stage_id_);
    stats_on_ = true;
  }
  start_ns_ = now_ns();
  next_stats_ns_ = start_ns_ + 1'000'000'000;
}

Node::~Node() {
  if (stats_on_) publish_stats(3);
  closing_ = true;
  pthread_kill(signal_thread_.native_handle(), quit_signal);
  signal_thread_.join();
}

void Node::ready() {
  if (stats_on_) publish_stats(1);  // announce the node (name, stage id) at once, not a second later
  log::info("ready: {} port(s), iceoryx {}{}", transport_.ports().size(), transport_.has_iox() ? "on" : "off",
            placed_.applied.empty() ? "" : ", " + placed_.applied);
  if (const char* fd_text = std::getenv("MYOFLOW_READY_FD")) {
    const int fd = std::atoi(fd_text);
    if (fd > 2) {
      [[maybe_unused]] auto n = ::write(fd, "ready\n", 6);
      close(fd);
    }
  }
}

void Node::warn_no_subscriber(double waited_s) const {
  log::warn("no subscriber on '{}' after {} s", params_.str("out"), waited_s);
}

bool Node::await(const std::function<bool()>& condition, double timeout_s) {
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (running() && !condition()) {
    if (now_ns() >= deadline) return false;
    wait(10'000'000);  // connections are not events we can wait on; 10 ms steps, only at start-up
  }
  return condition();
}

void Node::end_marker_lost() {
  log::error("no shared-memory chunk for the end-of-stream marker after 1 s: it is not sent, and downstream ends by its "
             "own timeout");
}

void Node::await_end_subscriber(const std::function<bool()>& connected) {
  const double w = params_.has("wait_for_subscribers_s") ? params_.real("wait_for_subscribers_s") : 0;
  if (w <= 0) return;
  const std::string out = params_.has("out") ? params_.str("out") : "out";
  log::info("end of stream: no subscriber on '{}' (one restarting?): waiting up to {} s for one", out, w);
  if (await(connected, w))
    log::info("end of stream: a subscriber on '{}' is back", out);
  else
    log::warn("end of stream: still no subscriber on '{}' after {} s: the marker reaches no one", out, w);
}

std::int64_t Node::uptime_ns() const noexcept { return now_ns() - start_ns_; }

void Node::stop() noexcept {
  stop_ = true;
  transport_.wake();
}

void Node::wait(std::int64_t timeout_ns) {
  std::int64_t now = now_ns();
  if (stats_on_ && now >= next_stats_ns_) {
    publish_stats(running() ? 1 : 2);
    next_stats_ns_ += 1'000'000'000 * (1 + (now - next_stats_ns_) / 1'000'000'000);
  }
  if (transport_.has_iox() && !roudi_lost_ && now >= next_roudi_check_ns_) {
    next_roudi_check_ns_ = now + 500'000'000;
    if (transport_.roudi_lost()) {
      roudi_lost_ = true;
      log::error("RouDi is gone (no answer on /tmp/roudi, or a new RouDi replaced the one this node registered with); "
                 "iceoryx 2.0 cannot reconnect: stopping, exit code {} so that the launcher starts this node again",
                 static_cast<int>(Exit::tempfail));
      stop();
    }
  }
  if (!running()) return;
  if (stats_on_) timeout_ns = std::min(timeout_ns, next_stats_ns_ - now);
  if (transport_.has_iox()) timeout_ns = std::min(timeout_ns, std::max<std::int64_t>(0, next_roudi_check_ns_ - now));
  transport_.wait(timeout_ns);
}

void Node::publish_stats(std::uint32_t state) {
  auto s = stats_.loan();
  if (!s) return;  // counted on the stats port
  const std::int64_t now = now_ns();
  start_trace(s->hdr, static_cast<std::uint32_t>(getpid()), now, -1, stage_id_, now);
  copy_name(s->node, name_);
  s->stage_id = stage_id_;
  s->pid = static_cast<std::uint32_t>(getpid());
  s->uptime_ns = now - start_ns_;
  s->state = state;
  s->n_ports = 0;
  for (const auto& c : transport_.ports()) {
    if (c->topic == stats_topic_ && !c->input) continue;
    if (s->n_ports == myoflow_msg_MAX_STAT_PORTS) break;
    msg::StagePortStats& p = s->ports[s->n_ports++];
    copy_name(p.topic, c->topic);
    p.flags = (c->input ? myoflow_msg_PORT_INPUT : 0u) | (c->shared_memory ? myoflow_msg_PORT_SHARED_MEMORY : 0u) |
              (c->loaned ? myoflow_msg_PORT_LOANED : 0u);
    p.reserved = 0;
    p.messages = c->messages;
    p.dropped = c->dropped;
    p.gaps = c->seq.gaps();
    p.version_mismatch = c->version_mismatch;
  }
  s->compute_count = compute_.count();
  s->compute_p50_ns = compute_.quantile(0.5);
  s->compute_p99_ns = compute_.quantile(0.99);
  s->compute_max_ns = compute_.max();
  s->cpu_ns = process_cpu_ns();
  compute_.reset();
  std::move(s).publish();
}

int run_stage(int argc, char** argv, std::string_view stage, std::string_view summary,
              const std::vector<ParamSpec>& specs, const std::function<void(Node&)>& body) {
  std::vector<std::string> words(argv + 1, argv + argc);
  for (const auto& w : words) {
    if (w == "--help" || w == "-h") {
      fmt::print("{}\n\n{}", summary, Params::help(stage, all_specs(stage, specs)));
      return 0;
    }
    if (w == "--describe") {  // for `myoflow graph check` and the launcher
      fmt::print("stage\t{}\t{}\n{}", stage, summary, Params::describe(all_specs(stage, specs)));
      return 0;
    }
  }
  try {
    bool roudi_lost = false;
    {
      Node node(stage, specs, words);
      body(node);
      roudi_lost = node.roudi_lost();
    }
    if (roudi_lost) return static_cast<int>(Exit::tempfail);
    log::info("stopped cleanly");
    return 0;
  } catch (const Error& e) {
    log::error("{}", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    log::error("internal error: {}", e.what());
    return static_cast<int>(Exit::software);
  }
}

}  // namespace myoflow::runtime
