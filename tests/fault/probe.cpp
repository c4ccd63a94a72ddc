// myoflow-fault-probe: the measuring process of the fault tests (tests/fault/).
//
//   role=pub    publishes `count` SampleBlocks on `topic` at rate_hz (the last flagged end of
//               stream) and times its own loan + publish of each: the publisher's latency,
//               which a slow subscriber must not move. Prints published/dropped/elapsed_ms and
//               publish_p50_ns/publish_p99_ns.
//   role=sub    takes SampleBlocks on `topic` until end of stream (or timeout_s), sleeping
//               take_delay_ms after each (a slow consumer); prints received/gaps/restarts.
//   role=watch  a graph node on a Prediction topic (`topic`): every interval_s one line
//               `interval t_s=.. n=.. gaps=.. e2e_p50_us=.. e2e_p99_us=..` on stdout, the end-to-end
//               latency of that interval only (from the first trace entry's t_in to the take),
//               so a soak can compare the start of a run with its end.
//   role=die-locked  what a client killed in the middle of a publish leaves behind, on demand:
//               offers a publisher on `topic`, takes the mutex of its port (as a publish does,
//               in shared memory) and dies by SIGKILL holding it. iceoryx 2.0.3's mutexes are not
//               robust, so RouDi blocks on it when it removes this process (roudi_watch.hpp).

#include <cinttypes>
#include <csignal>
#include <thread>

#include "iceoryx_posh/internal/popo/ports/publisher_port_data.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/latency_histogram.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("topic", "probe", "the topic under test", "in", "$type");
  s.insert(s.end(), {
                        {"role", "watch", "pub, sub, watch or die-locked"},
                        {"type", "Prediction", "watch: the topic's type (Prediction)"},
                        {"count", "1000", "pub: messages to publish"},
                        {"rate_hz", "1000", "pub: messages per second"},
                        {"take_delay_ms", "0", "sub, watch: sleep this long after each take (a slow consumer)"},
                        {"timeout_s", "60", "sub: stop after this long even without end of stream"},
                        {"interval_s", "1", "watch: seconds per interval line"},
                    });
  return s;
}

void pub(Node& node) {
  const Params& p = node.params();
  auto out = node.publisher<msg::SampleBlock>("topic");
  node.ready();
  if (!node.await_subscribers(out, 10)) throw Error(Exit::unavailable, "no subscriber on '{}'", p.str("topic"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // every subscriber of the test connects
  const auto count = static_cast<std::uint64_t>(p.integer("count"));
  const double rate = p.real("rate_hz");
  LatencyHistogram publish;
  const std::int64_t t0 = now_ns();
  for (std::uint64_t i = 0; i < count && node.running(); ++i) {
    sleep_until_ns(t0 + static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / rate));
    const std::int64_t t_start = now_ns();
    const auto fill = [&](msg::SampleBlock& m) {
      start_trace(m.hdr, 1, t_start, -1, node.stage_id(), t_start);
      m.n_channels = 1;
      m.n_samples = 1;
      m.sample_rate_hz = 1000;
      m.first_sample_index = i;
      m.data[0][0] = static_cast<float>(i);
    };
    if (i + 1 == count) {
      node.end_stream(out, fill);  // the last one carries the end of stream, through a full pool too
    } else if (auto m = out.loan()) {
      fill(*m);
      std::move(m).publish();
    } else {
      continue;  // counted as dropped on the port
    }
    publish.record(now_ns() - t_start);
  }
  fmt::print("published={} dropped={} elapsed_ms={:.1f} publish_p50_ns={} publish_p99_ns={}\n", out.counters().messages,
             out.counters().dropped, static_cast<double>(now_ns() - t0) / 1e6, publish.quantile(0.5),
             publish.quantile(0.99));
}

void sub(Node& node) {
  const Params& p = node.params();
  auto in = node.subscriber<msg::SampleBlock>("topic");
  node.ready();
  const auto delay = std::chrono::milliseconds(p.integer("take_delay_ms"));
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(p.real("timeout_s") * 1e9);
  bool end = false;
  std::uint64_t last_index = 0;
  while (node.running() && !end && now_ns() < deadline) {
    node.wait(50'000'000);
    while (auto m = in.take()) {
      last_index = m->first_sample_index;
      end = msg::is_end_of_stream(m->hdr);
      if (delay.count() > 0) std::this_thread::sleep_for(delay);
      if (end) break;
    }
  }
  const auto& c = in.counters();
  fmt::print("received={} gaps={} restarts={} last={} end={}\n", c.messages, c.seq.gaps(), c.seq.restarts(), last_index,
             end ? 1 : 0);
}

void watch(Node& node) {
  const Params& p = node.params();
  if (p.str("type") != "Prediction") throw Error(Exit::usage, "type={}: watch reads Prediction only", p.str("type"));
  auto in = node.subscriber<msg::Prediction>("topic");
  node.ready();
  const auto delay = std::chrono::milliseconds(p.integer("take_delay_ms"));
  const auto interval_ns = static_cast<std::int64_t>(p.real("interval_s") * 1e9);
  const std::int64_t t0 = now_ns();
  std::int64_t next = t0 + interval_ns;
  LatencyHistogram e2e;  // this interval only
  bool end = false;
  while (node.running() && !end) {
    node.wait(std::max<std::int64_t>(0, next - now_ns()));
    while (auto m = in.take()) {
      if (m->hdr.n_trace > 0) e2e.record(m.t_taken_ns() - m->hdr.trace[0].t_in_ns);
      end = msg::is_end_of_stream(m->hdr);
      if (delay.count() > 0) std::this_thread::sleep_for(delay);
      if (end) break;
    }
    if (now_ns() >= next || end) {
      fmt::print("interval t_s={:.1f} n={} gaps={} e2e_p50_us={:.1f} e2e_p99_us={:.1f}\n",
                 static_cast<double>(now_ns() - t0) / 1e9, e2e.count(), in.counters().seq.gaps(),
                 static_cast<double>(e2e.quantile(0.5)) / 1e3, static_cast<double>(e2e.quantile(0.99)) / 1e3);
      std::fflush(stdout);
      e2e.reset();
      next += interval_ns;
    }
  }
  fmt::print("watch: received={} gaps={} end={}\n", in.counters().messages, in.counters().seq.gaps(), end ? 1 : 0);
}

void die_locked(Node& node) {
  const std::string& topic = node.params().str("topic");
  // The iceoryx C++ runtime this node's C binding created: its port data is what RouDi locks.
  auto& runtime = iox::runtime::PoshRuntime::getInstance();
  const iox::capro::IdString_t instance(iox::cxx::TruncateToCapacity, topic.c_str());
  iox::popo::PublisherPortData* port = runtime.getMiddlewarePublisher({"myoflow", instance, "die-locked"});
  if (port == nullptr) throw Error(Exit::unavailable, "RouDi gave no publisher port for '{}'", topic);
  // Once RouDi has seen the offer, its removal of this process goes through the port's mutex.
  const std::int64_t deadline = now_ns() + 5'000'000'000;
  while (!port->m_offered.load() && now_ns() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!port->m_offered.load()) throw Error(Exit::unavailable, "RouDi did not see the offer of '{}' within 5 s", topic);
  node.ready();
  port->m_chunkSenderData.lock();
  log::info("holding the mutex of the publisher port on '{}': SIGKILL", topic);
  std::raise(SIGKILL);
}

void run(Node& node) {
  const std::string& role = node.params().str("role");
  if (role == "pub") return pub(node);
  if (role == "sub") return sub(node);
  if (role == "watch") return watch(node);
  if (role == "die-locked") return die_locked(node);
  throw Error(Exit::usage, "role={} is not one of pub, sub, watch, die-locked", role);
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-fault-probe", "Publisher, subscriber or latency watch of the fault tests.",
                   specs(), run);
}
