// myoflow-bench-pingpong: one side of the transport benchmark (`myoflow bench transport` runs
// both). `ping` publishes a payload of `size` on bench_ping, stamping the send time as its
// trace t_out at publish; `pong` takes it, notes the take time, and answers with a 2 KiB
// BenchPayload2k on bench_pong carrying that time. One message in flight at a time, paced at
// rate_hz. One-way latency = pong's take time - ping's publish time (one host, one clock);
// round trip = ping's take of the answer - its publish time.
// ping prints one line of key=value results on stdout.

#include <algorithm>
#include <cstring>
#include <vector>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/quantile.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  return {
      {"role", "", "ping or pong", true},
      {"size", "2k", "payload: 2k, 64k or 1m"},
      {"transport", "iox", "iox or dds"},
      {"count", "2000", "measured round trips (after warmup)"},
      {"warmup", "100", "round trips not measured"},
      {"rate_hz", "1000", "round trips per second at most"},
      {"timeout_s", "1", "an answer later than this counts as lost"},
  };
}

std::int64_t quantile(std::vector<std::int64_t>& v, double q) { return runtime::nearest_rank_unsorted(v, q); }

PortConfig port(const Params& p, const char* topic) {
  PortConfig c;
  c.topic = topic;
  c.backend = parse_backend(p.str("transport"));
  c.depth = 4;
  return c;
}

template <msg::Topic Ping> void pong(Node& node) {
  auto in = node.transport().subscriber<Ping>(port(node.params(), "bench_ping"));
  auto out = node.transport().publisher<msg::BenchPayload2k>(port(node.params(), "bench_pong"), node.stage_id());
  node.ready();
  std::uint64_t corrupt = 0;
  while (node.running()) {
    node.wait(100'000'000);
    while (auto m = in.take()) {
      // Read the ends of the payload, not all of it: a zero-copy reader touches what it uses.
      const auto expect = static_cast<std::uint8_t>(m->hdr.seq);
      if (m->data[0] != expect || m->data[sizeof m->data - 1] != expect) ++corrupt;
      auto r = out.loan();
      if (!r) continue;
      continue_trace(r->hdr, m->hdr, node.stage_id(), m.t_taken_ns());
      r->t_reply_ns = m.t_taken_ns();
      std::move(r).publish();
    }
  }
  if (corrupt > 0) log::error("{} payloads arrived corrupted", corrupt);
}

template <msg::Topic Ping> void ping(Node& node) {
  const Params& p = node.params();
  auto out = node.transport().publisher<Ping>(port(p, "bench_ping"), node.stage_id());
  auto in = node.transport().subscriber<msg::BenchPayload2k>(port(p, "bench_pong"));
  const auto count = static_cast<std::size_t>(p.integer("count"));
  const auto warmup = static_cast<std::size_t>(p.integer("warmup"));
  const auto period_ns = static_cast<std::int64_t>(1e9 / p.real("rate_hz"));
  const auto timeout_ns = static_cast<std::int64_t>(p.real("timeout_s") * 1e9);
  node.ready();
  if (!node.await_subscribers(out, 10)) throw Error(Exit::unavailable, "no pong subscribed to bench_ping in 10 s");
  // The pong's answer path must be connected too: ping until one answer comes back.
  std::vector<std::int64_t> one_way, rtt;
  one_way.reserve(count);
  rtt.reserve(count);
  std::size_t lost = 0;
  std::int64_t next = now_ns();
  for (std::size_t i = 0; node.running() && i < count + warmup; ++i) {
    sleep_until_ns(next);
    next += period_ns;
    auto m = out.loan();
    if (!m) {
      ++lost;
      continue;
    }
    const std::uint64_t seq = out.counters().messages;  // the seq publish() will stamp
    std::memset(m->data, static_cast<std::uint8_t>(seq), sizeof m->data);  // before the clock starts
    const std::int64_t t_in = now_ns();  // identifies this round's answer
    start_trace(m->hdr, 1, t_in, -1, node.stage_id(), t_in);
    std::move(m).publish();
    const std::int64_t deadline = now_ns() + timeout_ns;
    bool answered = false;
    while (!answered && node.running() && now_ns() < deadline) {
      node.wait(deadline - now_ns());
      while (auto r = in.take()) {
        if (r->hdr.n_trace < 1 || r->hdr.trace[0].t_in_ns != t_in) continue;  // a late answer to an earlier round
        const std::int64_t t_sent = r->hdr.trace[0].t_out_ns;
        if (i >= warmup) {
          one_way.push_back(r->t_reply_ns - t_sent);
          rtt.push_back(r.t_taken_ns() - t_sent);
        }
        answered = true;
      }
    }
    if (!answered && i >= warmup) ++lost;
  }
  const std::int64_t max_one_way = one_way.empty() ? 0 : *std::max_element(one_way.begin(), one_way.end());
  const std::int64_t max_rtt = rtt.empty() ? 0 : *std::max_element(rtt.begin(), rtt.end());
  fmt::print("received={} lost={} one_way_p50_ns={} one_way_p90_ns={} one_way_p99_ns={} one_way_max_ns={} "
             "rtt_p50_ns={} rtt_p99_ns={} rtt_max_ns={} shm={} loan={}\n",
             one_way.size(), lost, quantile(one_way, 0.5), quantile(one_way, 0.9), quantile(one_way, 0.99),
             max_one_way, quantile(rtt, 0.5), quantile(rtt, 0.99), max_rtt, out.counters().shared_memory ? 1 : 0,
             out.counters().loaned ? 1 : 0);
  std::fflush(stdout);
}

template <msg::Topic Ping> void run_role(Node& node) {
  const std::string& role = node.params().str("role");
  if (role == "ping") return ping<Ping>(node);
  if (role == "pong") return pong<Ping>(node);
  throw Error(Exit::usage, "role={} is not one of ping, pong", role);
}

void run(Node& node) {
  const std::string& size = node.params().str("size");
  if (size == "2k") return run_role<msg::BenchPayload2k>(node);
  if (size == "64k") return run_role<msg::BenchPayload64k>(node);
  if (size == "1m") return run_role<msg::BenchPayload1m>(node);
  throw Error(Exit::usage, "size={} is not one of 2k, 64k, 1m", size);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-bench-pingpong", "One side of the transport latency benchmark.", specs(), run);
}
