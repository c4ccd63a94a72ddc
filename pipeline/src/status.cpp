#include "myoflow/pipeline/status.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <utility>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/transport.hpp"
#include "myoflow/runtime/text.hpp"

namespace myoflow::pipeline {
namespace {

// Each sample crosses the pipe as one frame, a Frame then the sample, in one atomic write.
struct Frame {
  std::uint32_t kind;   // 1 StageStats, 2 Prediction, 3 LoopEvent
  std::uint32_t topic;  // Prediction: index into the watched topics
};
constexpr std::uint32_t frame_stats = 1, frame_prediction = 2, frame_event = 3;
static_assert(sizeof(Frame) + sizeof(msg::StageStats) <= PIPE_BUF && sizeof(Frame) + sizeof(msg::LoopEvent) <= PIPE_BUF &&
                  sizeof(Frame) + sizeof(msg::Prediction) <= PIPE_BUF,
              "a sample must cross the pipe in one atomic write");

std::size_t frame_size(std::uint32_t kind) {
  switch (kind) {
    case frame_stats: return sizeof(msg::StageStats);
    case frame_prediction: return sizeof(msg::Prediction);
    case frame_event: return sizeof(msg::LoopEvent);
    default: return 0;
  }
}

std::string us(std::int64_t ns) {
  if (ns <= 0) return "-";
  if (ns < 10'000) return fmt::format("{:.1f}us", static_cast<double>(ns) / 1e3);
  if (ns < 10'000'000) return fmt::format("{:.0f}us", static_cast<double>(ns) / 1e3);
  return fmt::format("{:.1f}ms", static_cast<double>(ns) / 1e6);
}

}  // namespace

namespace {

std::string name_of(const char* p, std::size_t n) { return std::string(p, strnlen(p, n)); }

std::atomic<int> g_monitor_stop{0};
void on_monitor_signal(int) { g_monitor_stop = 1; }

// One sample of T into the pipe as a frame; false once the pipe is gone.
template <class T> bool send(int fd, std::uint32_t kind, std::uint32_t topic, const T& sample) {
  char buf[sizeof(Frame) + sizeof(T)];
  const Frame f{kind, topic};
  std::memcpy(buf, &f, sizeof f);
  std::memcpy(buf + sizeof f, &sample, sizeof sample);
  return ::write(fd, buf, sizeof buf) == static_cast<ssize_t>(sizeof buf);
}

// The child: subscribe, forward, until SIGTERM, a closed pipe or the launcher's death.
[[noreturn]] void monitor_main(int fd, pid_t parent, std::uint32_t dds_domain, bool dds_too, const std::string& topic,
                               const std::vector<WatchedTopic>& watched) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != parent) std::_Exit(0);
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGTERM, on_monitor_signal);
  std::signal(SIGINT, SIG_IGN);  // Ctrl-C reaches the whole process group: the launcher decides
  log::set_source("launch-monitor");
  int code = 0;
  try {
    runtime::Transport t({fmt::format("myoflow_monitor_{}", getpid()), true, dds_domain, 10.0});
    runtime::PortConfig c;
    c.topic = topic;
    c.depth = 64;
    c.history = 1;  // each node's latest, including nodes that started before us
    std::vector<runtime::Subscriber<msg::StageStats>> stats;
    stats.push_back(t.subscriber<msg::StageStats>(c));
    if (dds_too) {
      c.backend = runtime::Backend::dds;
      stats.push_back(t.subscriber<msg::StageStats>(c));
    }
    std::vector<std::pair<std::uint32_t, runtime::Subscriber<msg::Prediction>>> predictions;
    std::vector<runtime::Subscriber<msg::LoopEvent>> events;
    for (std::size_t i = 0; i < watched.size(); ++i) {
      runtime::PortConfig w;
      w.topic = watched[i].topic;
      w.backend = runtime::parse_backend(watched[i].transport);
      w.depth = 64;
      if (watched[i].type == "LoopEvent") w.history = 16;  // the steps before we started (adapt keeps 16)
      if (watched[i].type == "Prediction")
        predictions.emplace_back(static_cast<std::uint32_t>(i), t.subscriber<msg::Prediction>(w));
      else if (watched[i].type == "LoopEvent")
        events.push_back(t.subscriber<msg::LoopEvent>(w));
    }
    auto forward = [&] {
      for (auto& sub : stats)
        while (auto s = sub.take())
          if (!send(fd, frame_stats, 0, *s)) return false;
      for (auto& [i, sub] : predictions)
        while (auto s = sub.take())
          if (!send(fd, frame_prediction, i, *s)) return false;
      for (auto& sub : events)
        while (auto s = sub.take())
          if (!send(fd, frame_event, 0, *s)) return false;
      return true;
    };
    while (g_monitor_stop == 0) {
      t.wait(200'000'000);
      if (!forward()) break;
    }
  } catch (const std::exception& e) {
    log::warn("no live view: {}", e.what());
    code = 1;
  }
  ::close(fd);
  std::exit(code);  // runs the iceoryx runtime's destructor: it unregisters from RouDi
}

}  // namespace

StatusBoard::StatusBoard(const Graph& g, const std::vector<const Node*>& local) {
  for (const Node* n : local) {
    NodeStatus s;
    s.id = n->id;
    s.stage = n->stage;
    s.host = n->host;
    nodes_.push_back(std::move(s));
  }
  last_.resize(nodes_.size());
  (void)g;
}

NodeStatus* StatusBoard::find(const std::string& id) {
  for (auto& n : nodes_)
    if (n.id == id) return &n;
  return nullptr;
}

void StatusBoard::update(const msg::StageStats& s, const std::string& stats_topic) {
  const std::string id = name_of(s.node, sizeof s.node);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    NodeStatus& n = nodes_[i];
    if (n.id != id) continue;
    if (n.pid > 0 && static_cast<pid_t>(s.pid) != n.pid) return;  // an earlier incarnation's last words
    n.has_stats = true;
    if (!n.exit_code && n.state != "respawning") {
      static const char* const states[] = {"starting", "running", "draining", "stopped"};
      n.state = s.state < 4 ? states[s.state] : "running";
    }
    n.uptime_s = static_cast<double>(s.uptime_ns) / 1e9;
    n.ports.clear();
    n.dropped = n.gaps = 0;
    const NodeStatus::Port* main_out = nullptr;
    const NodeStatus::Port* main_in = nullptr;
    for (std::uint32_t k = 0; k < std::min<std::uint32_t>(s.n_ports, myoflow_msg_MAX_STAT_PORTS); ++k) {
      const auto& p = s.ports[k];
      NodeStatus::Port q;
      q.topic = name_of(p.topic, sizeof p.topic);
      q.input = (p.flags & myoflow_msg_PORT_INPUT) != 0;
      q.shared_memory = (p.flags & myoflow_msg_PORT_SHARED_MEMORY) != 0;
      q.loaned = (p.flags & myoflow_msg_PORT_LOANED) != 0;
      q.messages = p.messages;
      q.dropped = p.dropped;
      q.gaps = p.gaps;
      if (q.topic == stats_topic) continue;  // a sink's own StageStats input is no data
      n.ports.push_back(q);
    }
    for (const auto& q : n.ports) {
      n.dropped += q.dropped;
      if (q.input) n.gaps += q.gaps;
      if (!q.input && main_out == nullptr) main_out = &q;
      if (q.input && main_in == nullptr) main_in = &q;
    }
    const NodeStatus::Port* main = main_out != nullptr ? main_out : main_in;
    n.messages = main != nullptr ? main->messages : 0;
    Last& l = last_[i];
    const double cpu_s = static_cast<double>(s.cpu_ns) / 1e9;
    if (l.pid == static_cast<pid_t>(s.pid) && n.uptime_s > l.uptime_s) {
      const double dt = n.uptime_s - l.uptime_s;
      n.rate_hz = static_cast<double>(n.messages - std::min(n.messages, l.messages)) / dt;
      n.cpu_share = std::max(0.0, cpu_s - static_cast<double>(l.cpu_ns) / 1e9) / dt;
    } else {
      n.rate_hz = n.uptime_s > 0 ? static_cast<double>(n.messages) / n.uptime_s : 0;
      n.cpu_share = n.uptime_s > 0 ? cpu_s / n.uptime_s : 0;
    }
    l = {static_cast<pid_t>(s.pid), n.uptime_s, n.messages, s.cpu_ns};
    n.compute_count = s.compute_count;
    n.p50_ns = s.compute_p50_ns;
    n.p99_ns = s.compute_p99_ns;
    n.max_ns = s.compute_max_ns;
    return;
  }
}

std::vector<std::string> StatusBoard::table() const {
  std::vector<std::string> out;
  out.push_back(fmt::format("{:<14} {:<10} {:>7} {:>10} {:>7} {:>7} {:>9} {:>9} {:>6} {:>8}", "node", "state", "pid",
                            "rate/s", "drops", "gaps", "p50", "p99", "cpu%", "restarts"));
  for (const auto& n : nodes_) {
    const std::string state = n.exit_code ? fmt::format("{} {}", n.state, *n.exit_code) : n.state;
    out.push_back(fmt::format("{:<14} {:<10} {:>7} {:>10} {:>7} {:>7} {:>9} {:>9} {:>6} {:>8}", n.id, state,
                              n.pid > 0 ? std::to_string(n.pid) : "-",
                              n.has_stats ? fmt::format("{:.1f}", n.rate_hz) : "-", n.dropped, n.gaps,
                              n.compute_count > 0 ? us(n.p50_ns) : "-", n.compute_count > 0 ? us(n.p99_ns) : "-",
                              n.has_stats ? fmt::format("{:.1f}", 100 * n.cpu_share) : "-", n.restarts));
  }
  return out;
}

std::string StatusBoard::plain_line(const NodeStatus& n) {
  return fmt::format("status {} state={}{} pid={} rate={}/s messages={} drops={} gaps={} p50={} p99={} cpu={} restarts={}",
                     n.id, n.state, n.exit_code ? fmt::format(" exit={}", *n.exit_code) : "", n.pid,
                     n.has_stats ? fmt::format("{:.1f}", n.rate_hz) : "-", n.messages, n.dropped, n.gaps,
                     n.compute_count > 0 ? us(n.p50_ns) : "-", n.compute_count > 0 ? us(n.p99_ns) : "-",
                     n.has_stats ? fmt::format("{:.1f}%", 100 * n.cpu_share) : "-", n.restarts);
}

std::string StatusBoard::json_line(const std::string& graph, const NodeStatus& n, double unix_time_s) {
  std::string ports;
  for (const auto& p : n.ports)
    ports += fmt::format(
        "{}{{\"topic\":{},\"direction\":\"{}\",\"messages\":{},\"dropped\":{},\"gaps\":{},\"shared_memory\":{},"
        "\"loaned\":{}}}",
        ports.empty() ? "" : ",", runtime::json_quote(p.topic), p.input ? "in" : "out", p.messages, p.dropped, p.gaps,
        p.shared_memory, p.loaned);
  const bool lat = n.compute_count > 0;
  return fmt::format(
      "{{\"event\":\"status\",\"time\":{:.3f},\"graph\":{},\"node\":{},\"stage\":{},\"host\":{},\"state\":\"{}\",\"pid\":{},\"exit_code\":{},"
      "\"restarts\":{},\"stats\":{},\"uptime_s\":{:.3f},\"rate_hz\":{:.3f},\"messages\":{},\"dropped\":{},\"gaps\":{},"
      "\"compute_count\":{},\"compute_p50_us\":{},\"compute_p99_us\":{},\"compute_max_us\":{},\"cpu_share\":{:.4f},\"ports\":[{}]}}",
      unix_time_s, runtime::json_quote(graph), runtime::json_quote(n.id), runtime::json_quote(n.stage), runtime::json_quote(n.host), n.state, n.pid,
      n.exit_code ? std::to_string(*n.exit_code) : "null", n.restarts, n.has_stats, n.uptime_s, n.rate_hz, n.messages,
      n.dropped, n.gaps, n.compute_count, lat ? fmt::format("{:.3f}", static_cast<double>(n.p50_ns) / 1e3) : "null",
      lat ? fmt::format("{:.3f}", static_cast<double>(n.p99_ns) / 1e3) : "null",
      lat ? fmt::format("{:.3f}", static_cast<double>(n.max_ns) / 1e3) : "null", n.cpu_share, ports);
}

// ---- StatusMonitor ------------------------------------------------------------------------------

StatusMonitor StatusMonitor::start(std::uint32_t dds_domain, bool dds_too, const std::string& stats_topic,
                                   const std::vector<WatchedTopic>& watched) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw Error(Exit::software, "pipe: {}", std::strerror(errno));
  const pid_t parent = getpid();
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(Exit::software, "fork: {}", std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    monitor_main(fds[1], parent, dds_domain, dds_too, stats_topic, watched);
  }
  ::close(fds[1]);
  fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
  StatusMonitor m;
  m.pid_ = pid;
  m.fd_ = fds[0];
  return m;
}

StatusMonitor::StatusMonitor(StatusMonitor&& o) noexcept
    : pid_(std::exchange(o.pid_, -1)), fd_(std::exchange(o.fd_, -1)), carry_(std::move(o.carry_)) {}

StatusMonitor& StatusMonitor::operator=(StatusMonitor&& o) noexcept {
  if (this != &o) {
    stop();
    pid_ = std::exchange(o.pid_, -1);
    fd_ = std::exchange(o.fd_, -1);
    carry_ = std::move(o.carry_);
  }
  return *this;
}

Polled StatusMonitor::poll() {
  Polled out;
  if (fd_ < 0) return out;
  char buf[4 * PIPE_BUF];
  for (;;) {
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n <= 0) break;  // EAGAIN: nothing more now; 0: the monitor ended
    carry_.append(buf, static_cast<std::size_t>(n));
  }
  std::size_t at = 0;
  while (carry_.size() - at >= sizeof(Frame)) {
    Frame f;
    std::memcpy(&f, carry_.data() + at, sizeof f);
    const std::size_t n = frame_size(f.kind);
    if (n == 0) {  // cannot happen with our own child; do not read garbage on
      carry_.clear();
      return out;
    }
    if (carry_.size() - at < sizeof f + n) break;
    const char* p = carry_.data() + at + sizeof f;
    if (f.kind == frame_stats) {
      std::memcpy(&out.stats.emplace_back(), p, n);
    } else if (f.kind == frame_prediction) {
      auto& [topic, sample] = out.predictions.emplace_back();
      topic = f.topic;
      std::memcpy(&sample, p, n);
    } else {
      std::memcpy(&out.events.emplace_back(), p, n);
    }
    at += sizeof f + n;
  }
  carry_.erase(0, at);
  return out;
}

void StatusMonitor::stop() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  int status = 0;
  for (int i = 0; i < 150; ++i) {
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

}  // namespace myoflow::pipeline
