// The web monitor (web_monitor.hpp): the HTTP side (cpp-httplib, a thread pool of its own) and
// the state it serves, which the launcher's thread fills in update().

#include "myoflow/pipeline/web_monitor.hpp"

#include <fcntl.h>
#include <sys/random.h>

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/text.hpp"
#include "web_assets.hpp"

namespace myoflow::pipeline {


namespace {

constexpr std::size_t max_history = 1200;       // status snapshots and loop events kept for a late page
constexpr std::size_t max_samples = 20000;      // latency samples per hop per second, at most
constexpr std::int64_t prediction_period_ns = 100'000'000;

std::string name_of(const char* p, std::size_t n) { return std::string(p, strnlen(p, n)); }

// A number for JSON: finite, or null.
std::string num(double v, int digits = 3) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "null"; }
std::string fraction(double v) { return v < 0 ? "null" : num(v, 4); }

std::string random_token() {
  unsigned char bytes[16];
  if (getrandom(bytes, sizeof bytes, 0) != static_cast<ssize_t>(sizeof bytes))
    throw Error(Exit::software, "getrandom: {}", std::strerror(errno));
  std::string out;
  for (unsigned char b : bytes) out += fmt::format("{:02x}", b);
  return out;
}

bool loopback(const std::string& address) {
  return address == "127.0.0.1" || address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

// The last non-empty line of a node's log (what it said last), cut to 240 characters.
std::string last_line(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  in.seekg(from);
  std::string tail(static_cast<std::size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
  const auto nl = tail.rfind('\n');
  std::string line = nl == std::string::npos ? tail : tail.substr(nl + 1);
  if (line.size() > 240) line = line.substr(0, 237) + "...";
  return line;
}

std::int64_t quantile(std::vector<std::int64_t>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string error_json(const std::string& why) { return fmt::format("{{\"error\":{}}}\n", runtime::json_quote(why)); }

}  // namespace

WebOptions parse_web_address(const std::string& text) {
  WebOptions o;
  std::string host = text, port;
  if (!text.empty() && text.front() == '[') {  // [::1]:8765
    const auto close = text.find(']');
    if (close == std::string::npos) throw Error(Exit::usage, "--web {}: an IPv6 address needs its closing ]", text);
    host = text.substr(1, close - 1);
    if (close + 1 < text.size()) {
      if (text[close + 1] != ':') throw Error(Exit::usage, "--web {}: expected :PORT after ]", text);
      port = text.substr(close + 2);
    }
  } else if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  } else if (!text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    host.clear();
    port = text;
  }
  if (!host.empty()) o.address = host;
  if (!port.empty() || (text.find(':') != std::string::npos)) {
    if (port.empty() || port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        std::stoi(port) > 65535)
      throw Error(Exit::usage, "--web {}: the port must be a number from 0 to 65535 (0: any free port)", text);
    o.port = std::stoi(port);
  }
  return o;
}

struct WebMonitor::State {
  // Set at construction, read by every thread.
  std::string graph_name, graph_json, log_dir;
  WebOptions opt;
  std::vector<WatchedTopic> watched;
  struct AdaptNode {
    std::string id, trigger;  // <store>/adapt.now
  };
  std::vector<AdaptNode> adapt_nodes;
  std::vector<std::string> allowed_hosts;  // Host headers a loopback server answers

  // Filled by update() (the launcher's thread); the rest are under `mutex`.
  std::int64_t start_ns = runtime::now_ns(), next_status_ns = 0, next_prediction_ns = 0;
  std::map<std::uint32_t, std::string> stage_names;  // stage id -> node id, from StageStats
  struct Topic {
    std::string producer;
    bool swapped = false;  // its producer takes model updates (served), else it is a static twin
    bool any = false;
    std::uint64_t version = 0, predictions = 0;
    std::int32_t gesture = -1, label = -1;
    double confidence = 0;
    std::uint32_t session = 0;
    std::uint64_t window = 0;
    struct Score {
      std::uint64_t labelled = 0, right = 0;
    };
    std::map<std::uint32_t, Score> sessions;
  };
  std::vector<Topic> topics;  // parallel to watched (Prediction ones used)
  std::map<std::string, std::vector<std::int64_t>> hop_ns;  // over the current second: "a -> b", "end to end <topic>"
  std::map<std::string, std::string> last_logs;

  std::mutex mutex;
  std::condition_variable changed;
  bool stopping = false;
  std::uint64_t seq = 0;  // of the last item
  struct Item {
    std::uint64_t seq;
    std::string event, data;  // SSE event name and its JSON
  };
  std::deque<Item> history;  // status and loop items
  std::string prediction_json, state_json = "{}";
  std::uint64_t prediction_seq = 0;
  int clients = 0;

  std::unique_ptr<httplib::Server> server;
  std::thread thread;  // runs the server's accept loop

  void push(std::string event, std::string data) {
    std::lock_guard lock(mutex);
    history.push_back({++seq, std::move(event), std::move(data)});
    while (history.size() > max_history) history.pop_front();
    changed.notify_all();
  }

  double since_start(std::int64_t t_ns) const { return static_cast<double>(t_ns - start_ns) / 1e9; }

  void take_prediction(std::size_t i, const msg::Prediction& p, std::int64_t now);
  void take_event(const msg::LoopEvent& e, std::int64_t now);
  std::string status_json(const StatusBoard& board, std::int64_t now);
  std::string predictions_json() const;
};

void WebMonitor::State::take_prediction(std::size_t i, const msg::Prediction& p, std::int64_t now) {
  if (i >= topics.size() || msg::is_end_of_stream(p.hdr)) return;
  Topic& t = topics[i];
  if (t.any && p.model_version != t.version) {
    push("loop", fmt::format("{{\"kind\":\"swap\",\"t\":{},\"topic\":{},\"node\":{},\"from\":{},\"to\":{},\"session\":{},"
                             "\"window\":{}}}",
                             num(since_start(now)), runtime::json_quote(watched[i].topic), runtime::json_quote(t.producer), t.version,
                             p.model_version, p.hdr.session_id, p.window_index));
  }
  t.any = true;
  ++t.predictions;
  t.version = p.model_version;
  t.gesture = p.gesture;
  t.label = p.hdr.label;
  t.session = p.hdr.session_id;
  t.window = p.window_index;
  t.confidence = p.gesture >= 0 && static_cast<std::uint32_t>(p.gesture) < std::min(p.n_classes, msg::max_classes)
                     ? static_cast<double>(p.probabilities[p.gesture])
                     : 0;
  if (p.hdr.label >= 0) {
    Topic::Score& s = t.sessions[p.hdr.session_id];
    ++s.labelled;
    if (p.gesture == p.hdr.label) ++s.right;
  }
  // Hops and the end-to-end latency, from the trace the prediction carries.
  const std::uint32_t n = std::min(p.hdr.n_trace, msg::max_trace);
  auto name = [&](std::uint32_t k) {
    const auto it = stage_names.find(p.hdr.trace[k].stage_id);
    return it != stage_names.end() ? it->second : fmt::format("stage {}", p.hdr.trace[k].stage_id);
  };
  auto add = [&](const std::string& key, std::int64_t ns) {
    auto& v = hop_ns[key];
    if (v.size() < max_samples && ns >= 0) v.push_back(ns);
  };
  for (std::uint32_t k = 0; k + 1 < n; ++k)
    add(name(k) + " -> " + name(k + 1), p.hdr.trace[k + 1].t_in_ns - p.hdr.trace[k].t_out_ns);
  if (n >= 2) add("end to end: " + name(0) + " -> " + name(n - 1), p.hdr.trace[n - 1].t_out_ns - p.hdr.trace[0].t_in_ns);
}

void WebMonitor::State::take_event(const msg::LoopEvent& e, std::int64_t now) {
  static const char* const kinds[] = {"", "session", "started", "published", "rejected", "failed"};
  const char* kind = e.kind < 6 ? kinds[e.kind] : "";
  if (*kind == '\0') return;
  push("loop", fmt::format(
                   "{{\"kind\":\"{}\",\"t\":{},\"session\":{},\"version\":{},\"served_version\":{},\"windows\":{},"
                   "\"method\":{},\"seconds\":{},\"session_s\":{},\"start_accuracy\":{},\"served_accuracy\":{},"
                   "\"candidate_accuracy\":{},\"agreement\":{},\"served_classes\":{},\"candidate_classes\":{},\"text\":{}}}",
                   kind, num(since_start(now)), e.hdr.session_id, e.version, e.served_version, e.windows,
                   runtime::json_quote(name_of(e.method, sizeof e.method)), num(e.seconds), num(e.session_s),
                   fraction(e.start_accuracy), fraction(e.served_accuracy), fraction(e.candidate_accuracy),
                   fraction(e.agreement), e.served_classes, e.candidate_classes, runtime::json_quote(name_of(e.text, sizeof e.text))));
}

std::string WebMonitor::State::predictions_json() const {
  std::string out = "[";
  for (std::size_t i = 0; i < topics.size(); ++i) {
    if (watched[i].type != "Prediction") continue;
    const Topic& t = topics[i];
    std::string sessions;
    for (const auto& [id, s] : t.sessions)
      sessions += fmt::format("{}{{\"session\":{},\"labelled\":{},\"right\":{}}}", sessions.empty() ? "" : ",", id,
                              s.labelled, s.right);
    out += fmt::format("{}{{\"topic\":{},\"node\":{},\"served\":{},\"predictions\":{},\"gesture\":{},\"confidence\":{},"
                       "\"version\":{},\"label\":{},\"session\":{},\"window\":{},\"sessions\":[{}]}}",
                       out.size() > 1 ? "," : "", runtime::json_quote(watched[i].topic), runtime::json_quote(t.producer), t.swapped,
                       t.predictions, t.any ? std::to_string(t.gesture) : "null", num(t.confidence, 4), t.version,
                       t.label, t.session, t.window, sessions);
  }
  return out + "]";
}

std::string WebMonitor::State::status_json(const StatusBoard& board, std::int64_t now) {
  std::string nodes;
  for (const NodeStatus& n : board.nodes()) {
    std::string ports;
    for (const auto& p : n.ports)
      ports += fmt::format("{}{{\"topic\":{},\"input\":{},\"shared_memory\":{},\"loaned\":{},\"messages\":{},"
                           "\"dropped\":{},\"gaps\":{}}}",
                           ports.empty() ? "" : ",", runtime::json_quote(p.topic), p.input, p.shared_memory, p.loaned, p.messages,
                           p.dropped, p.gaps);
    const bool lat = n.compute_count > 0;
    nodes += fmt::format(
        "{}{{\"id\":{},\"stage\":{},\"state\":{},\"pid\":{},\"restarts\":{},\"exit_code\":{},\"stats\":{},"
        "\"rate_hz\":{},\"messages\":{},\"dropped\":{},\"gaps\":{},\"p50_us\":{},\"p99_us\":{},\"max_us\":{},"
        "\"cpu_share\":{},\"last_log\":{},\"ports\":[{}]}}",
        nodes.empty() ? "" : ",", runtime::json_quote(n.id), runtime::json_quote(n.stage), runtime::json_quote(n.state), n.pid, n.restarts,
        n.exit_code ? std::to_string(*n.exit_code) : "null", n.has_stats, num(n.rate_hz), n.messages, n.dropped, n.gaps,
        lat ? num(static_cast<double>(n.p50_ns) / 1e3) : "null", lat ? num(static_cast<double>(n.p99_ns) / 1e3) : "null",
        lat ? num(static_cast<double>(n.max_ns) / 1e3) : "null", n.has_stats ? num(n.cpu_share) : "null",
        runtime::json_quote(last_logs[n.id]), ports);
  }
  std::string hops;
  for (auto& [key, v] : hop_ns) {
    if (v.empty()) continue;
    const std::size_t count = v.size();
    const std::int64_t p50 = quantile(v, 0.5), p99 = quantile(v, 0.99);
    hops += fmt::format("{}{{\"name\":{},\"count\":{},\"p50_us\":{},\"p99_us\":{}}}", hops.empty() ? "" : ",",
                        runtime::json_quote(key), count, num(static_cast<double>(p50) / 1e3), num(static_cast<double>(p99) / 1e3));
    v.clear();
  }
  return fmt::format("{{\"t\":{},\"time\":{},\"graph\":{},\"nodes\":[{}],\"hops\":[{}],\"predictions\":{}}}",
                     num(since_start(now)), num(static_cast<double>(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count()) / 1e3), runtime::json_quote(graph_name),
                     nodes, hops, predictions_json());
}

WebMonitor::WebMonitor(const Graph& g, const CheckResult& checked, const std::vector<const Node*>& local,
                       std::string log_dir, WebOptions o)
    : s_(std::make_unique<State>()) {
  State& s = *s_;
  s.graph_name = g.name;
  s.log_dir = std::move(log_dir);
  s.opt = std::move(o);
  if (s.opt.token.empty()) s.opt.token = random_token();

  // The graph as its file and the topics define it; an edge's queue is its consumer's port's.
  std::string nodes, edges;
  for (const Node& n : g.nodes) {
    const bool here = std::find(local.begin(), local.end(), &n) != local.end();
    nodes += fmt::format("{}{{\"id\":{},\"stage\":{},\"host\":{},\"local\":{},\"required\":{},\"respawn\":{}}}",
                         nodes.empty() ? "" : ",", runtime::json_quote(n.id), runtime::json_quote(n.stage), runtime::json_quote(n.host), here,
                         n.required, runtime::json_quote(n.respawn));
    if (n.stage == "adapt" && here) {
      const Param* store = n.param("store");
      s.adapt_nodes.push_back({n.id, (store != nullptr ? store->value : std::string("adapt-store")) + "/adapt.now"});
    }
  }
  std::map<std::string, bool> takes_updates;  // node -> it reads a ModelUpdate topic some node produces
  for (const Edge& e : checked.edges) {
    const Node* to = nullptr;
    for (const Node& n : g.nodes)
      if (n.id == e.to_node) to = &n;
    const Param* overflow = to != nullptr ? to->param(e.to_port + ".overflow") : nullptr;
    int depth = 16;
    for (const PortUse& p : checked.ports)
      if (p.node == e.to_node && p.port == e.to_port) depth = p.depth;
    edges += fmt::format("{}{{\"topic\":{},\"type\":{},\"transport\":{},\"from\":{},\"from_port\":{},\"to\":{},"
                         "\"to_port\":{},\"overflow\":{},\"depth\":{}}}",
                         edges.empty() ? "" : ",", runtime::json_quote(e.topic), runtime::json_quote(e.type), runtime::json_quote(e.transport),
                         runtime::json_quote(e.from_node), runtime::json_quote(e.from_port), runtime::json_quote(e.to_node), runtime::json_quote(e.to_port),
                         runtime::json_quote(overflow != nullptr ? overflow->value : "drop-oldest"), depth);
    if (e.type == "ModelUpdate") takes_updates[e.to_node] = true;
  }
  // Every Prediction and LoopEvent topic a local node produces is watched.
  for (const PortUse& p : checked.ports) {
    if (p.input || (p.type != "Prediction" && p.type != "LoopEvent")) continue;
    if (std::none_of(local.begin(), local.end(), [&](const Node* n) { return n->id == p.node; })) continue;
    s.watched.push_back({p.topic, p.type, p.transport});
    State::Topic t;
    t.producer = p.node;
    t.swapped = takes_updates[p.node];
    s.topics.push_back(t);
  }
  s.graph_json = fmt::format("{{\"graph\":{},\"file\":{},\"nodes\":[{}],\"edges\":[{}],\"actions\":{}}}",
                             runtime::json_quote(g.name), runtime::json_quote(g.file), nodes, edges,
                             s.adapt_nodes.empty() ? "[]" : "[\"adapt-now\"]");

  s.server = std::make_unique<httplib::Server>();
  httplib::Server& svr = *s.server;
  svr.set_socket_options([](socket_t fd) {
    httplib::default_socket_options(fd);
    fcntl(fd, F_SETFD, FD_CLOEXEC);
  });
  svr.set_payload_max_length(4096);
  // A connection holds a pool thread while it is kept alive, and a browser opens several: short
  // keep-alive and a pool well above the streams allowed, so a request never waits for a thread.
  svr.set_keep_alive_max_count(100);
  svr.set_keep_alive_timeout(1);
  const std::size_t threads = static_cast<std::size_t>(s.opt.max_clients) + 12;
  svr.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  const bool on_loopback = loopback(s.opt.address);
  svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    State& st = *s_;
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("X-Frame-Options", "DENY");
    res.set_header("Content-Security-Policy", "default-src 'self'; style-src 'self' 'unsafe-inline'; frame-ancestors 'none'");
    if (!st.allowed_hosts.empty()) {
      const std::string host = req.get_header_value("Host");
      if (std::find(st.allowed_hosts.begin(), st.allowed_hosts.end(), host) == st.allowed_hosts.end()) {
        res.status = 403;
        res.set_content(error_json(fmt::format("Host '{}' is not this monitor's address; it answers {} only", host,
                                               st.allowed_hosts.front())),
                        "application/json");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  svr.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404)
      res.set_content(error_json(fmt::format("no such path: {} (the page is /, its data under /api/)", req.path)),
                      "application/json");
    else if (res.status == 400)
      res.set_content(error_json("bad request: malformed, or a POST without Content-Length (an empty body is fine)"),
                      "application/json");
    else if (res.status == 413)
      res.set_content(error_json("the request body is too large (at most 4096 bytes)"), "application/json");
    else
      res.set_content(error_json(fmt::format("HTTP {}", res.status)), "application/json");
  });
  for (const WebAsset& a : web_assets()) {
    svr.Get(std::string(a.path), [a](const httplib::Request&, httplib::Response& res) {
      res.set_content(a.body.data(), a.body.size(), std::string(a.type).c_str());
    });
  }
  svr.Get("/api/graph", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(s_->graph_json, "application/json");
  });
  svr.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(s_->mutex);
    res.set_content(s_->state_json, "application/json");
  });
  svr.Get("/api/stream", [this](const httplib::Request&, httplib::Response& res) {
    State& st = *s_;
    {
      std::lock_guard lock(st.mutex);
      if (st.stopping || st.clients >= st.opt.max_clients) {
        res.status = 503;
        res.set_content(error_json(fmt::format("at most {} live pages at once", st.opt.max_clients)), "application/json");
        return;
      }
      ++st.clients;
    }
    // Each connection: the graph and the history first, then whatever is new, as it comes.
    auto last = std::make_shared<std::uint64_t>(0);
    auto last_prediction = std::make_shared<std::uint64_t>(0);
    auto first = std::make_shared<bool>(true);
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, last, last_prediction, first](std::size_t, httplib::DataSink& sink) {
          State& w = *s_;
          std::string out;
          {
            std::unique_lock lock(w.mutex);
            if (*first) {
              out += "retry: 2000\nevent: graph\ndata: " + w.graph_json + "\n\n";
              *first = false;
            } else {
              w.changed.wait_for(lock, std::chrono::seconds(1), [&] {
                return w.stopping || w.seq > *last || w.prediction_seq > *last_prediction;
              });
            }
            for (const auto& item : w.history)
              if (item.seq > *last) out += "event: " + item.event + "\ndata: " + item.data + "\n\n";
            *last = w.seq;
            if (w.prediction_seq > *last_prediction) {
              out += "event: prediction\ndata: " + w.prediction_json + "\n\n";
              *last_prediction = w.prediction_seq;
            }
            if (w.stopping) {  // what is left, then the end: the page keeps the last state
              out += "event: end\ndata: {}\n\n";
              sink.write(out.data(), out.size());
              sink.done();
              return true;
            }
          }
          if (out.empty()) out = ": idle\n\n";  // a comment: the connection is alive
          return sink.write(out.data(), out.size());
        },
        [this](bool) {
          std::lock_guard lock(s_->mutex);
          --s_->clients;
          s_->changed.notify_all();  // stop() waits for the last page to have its "end"
        });
  });
  svr.Post("/api/adapt-now", [this](const httplib::Request& req, httplib::Response& res) {
    State& st = *s_;
    const std::string auth = req.get_header_value("Authorization");
    const std::string want = "Bearer " + st.opt.token;
    if (auth.empty()) {
      res.status = 401;
      res.set_header("WWW-Authenticate", "Bearer");
      res.set_content(error_json("an action needs the token the launcher printed: Authorization: Bearer <token>"),
                      "application/json");
      return;
    }
    // Compares every byte, so the time taken does not tell how much of the token was right.
    unsigned diff = auth.size() != want.size() ? 1u : 0u;
    for (std::size_t i = 0; i < std::min(auth.size(), want.size()); ++i) diff |= static_cast<unsigned>(auth[i] ^ want[i]);
    if (diff != 0) {
      res.status = 403;
      res.set_content(error_json("wrong token"), "application/json");
      return;
    }
    if (st.adapt_nodes.empty()) {
      res.status = 409;
      res.set_content(error_json("this graph runs no adapt node here: nothing to adapt"), "application/json");
      return;
    }
    std::string done;
    for (const auto& a : st.adapt_nodes) {
      std::ofstream(a.trigger) << "web monitor\n";
      const bool ok = std::filesystem::exists(a.trigger);
      done += fmt::format("{}{{\"node\":{},\"file\":{},\"written\":{}}}", done.empty() ? "" : ",", runtime::json_quote(a.id),
                          runtime::json_quote(a.trigger), ok);
    }
    log::info("web monitor: adapt now, asked by {} ({})", req.remote_addr, done);
    res.status = 202;
    res.set_content(fmt::format("{{\"requested\":[{}]}}\n", done), "application/json");
  });
  // The wrong method on a known path: 405 and what it takes.
  auto only = [](const char* allow) {
    return [allow](const httplib::Request& req, httplib::Response& res) {
      res.status = 405;
      res.set_header("Allow", allow);
      res.set_content(error_json(fmt::format("{} takes {} only", req.path, allow)), "application/json");
    };
  };
  svr.Get("/api/adapt-now", only("POST"));
  for (const char* path : {"/", "/api/graph", "/api/state", "/api/stream"}) {
    svr.Post(path, only("GET"));
    svr.Put(path, only("GET"));
    svr.Delete(path, only("GET"));
  }

  int port = s.opt.port;
  if (port == 0) {
    port = svr.bind_to_any_port(s.opt.address);
    if (port < 0) throw Error(Exit::unavailable, "web monitor: cannot listen on {} (any port)", s.opt.address);
  } else if (!svr.bind_to_port(s.opt.address, port)) {
    throw Error(Exit::unavailable, "web monitor: cannot listen on {}:{} ({}); choose another with --web ADDR:PORT",
                s.opt.address, port, std::strerror(errno));
  }
  s.opt.port = port;
  if (on_loopback)
    for (const char* h : {"127.0.0.1", "localhost", "[::1]"}) s.allowed_hosts.push_back(fmt::format("{}:{}", h, port));
}

void WebMonitor::serve() {
  if (!s_->thread.joinable()) s_->thread = std::thread([this] { s_->server->listen_after_bind(); });
}

WebMonitor::~WebMonitor() { stop(); }

std::string WebMonitor::url() const {
  const std::string& a = s_->opt.address;
  return fmt::format("http://{}:{}/", a.find(':') != std::string::npos ? "[" + a + "]" : a, s_->opt.port);
}
const std::string& WebMonitor::token() const { return s_->opt.token; }
const std::vector<WatchedTopic>& WebMonitor::watched() const { return s_->watched; }

void WebMonitor::update(const Polled& p, const StatusBoard& board) {
  State& s = *s_;
  const std::int64_t now = runtime::now_ns();
  for (const auto& st : p.stats) s.stage_names[st.stage_id] = name_of(st.node, sizeof st.node);
  bool predicted = false;
  for (const auto& [i, pr] : p.predictions) {
    s.take_prediction(i, pr, now);
    predicted = true;
  }
  for (const auto& e : p.events) s.take_event(e, now);
  if (predicted && now >= s.next_prediction_ns) {
    s.next_prediction_ns = now + prediction_period_ns;
    std::string json = s.predictions_json();
    std::lock_guard lock(s.mutex);
    s.prediction_json = std::move(json);
    ++s.prediction_seq;
    s.changed.notify_all();
  }
  if (now >= s.next_status_ns) {
    s.next_status_ns = now + 1'000'000'000;
    for (const NodeStatus& n : board.nodes())
      s.last_logs[n.id] = last_line(s.log_dir + "/" + n.id + ".log");
    std::string json = s.status_json(board, now);
    {
      std::lock_guard lock(s.mutex);
      s.state_json = json;
    }
    s.push("status", std::move(json));
  }
}

void WebMonitor::finish(const StatusBoard& board) {
  State& s = *s_;
  s.next_status_ns = 0;  // the final state goes out now, whatever the period
  update({}, board);
  stop();
}

void WebMonitor::stop() {
  State& s = *s_;
  {
    std::lock_guard lock(s.mutex);
    if (s.stopping && !s.thread.joinable()) return;
    s.stopping = true;
    s.changed.notify_all();
  }
  {
    // The server's stop() ends a chunked stream without calling its provider again, so a page
    // whose provider was between two calls would miss what is left and "end". Each stream writes
    // them and ends itself on `stopping`; wait for that, bounded (a page that reads nothing must
    // not hold the launcher).
    std::unique_lock lock(s.mutex);
    s.changed.wait_for(lock, std::chrono::seconds(2), [&] { return s.clients == 0; });
  }
  if (s.server) s.server->stop();
  if (s.thread.joinable()) s.thread.join();
}

}  // namespace myoflow::pipeline
