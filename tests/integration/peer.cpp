// myoflow-test-peer: the publisher or subscriber process of the integration tests.
//
//   pub: waits for a subscriber, publishes `count` messages whose payload bytes are a function
//        of their seq, the last one flagged end of stream; prints elapsed_ms.
//   sub: takes until end of stream (or timeout_s), checks order and every payload byte, and
//        prints received/gaps/in_order/intact/version_mismatch/shm/loan.
// foreign_version=N makes pub write through the raw iceoryx C API with schema version N, as a
// process built from other schemas would.

#include <thread>

#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

extern "C" {
#include <iceoryx_binding_c/publisher.h>
}

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("topic", "peer", "the topic under test");
  s.insert(s.end(), {
                        {"role", "", "pub or sub", true},
                        {"size", "2k", "payload: 2k, 64k or 1m"},
                        {"count", "100", "messages to publish"},
                        {"rate_hz", "0", "messages per second; 0 = as fast as the transport takes them"},
                        {"take_delay_ms", "0", "sub: sleep this long after each take (a slow consumer)"},
                        {"timeout_s", "20", "sub: stop after this long even without end of stream"},
                        {"foreign_version", "0", "pub: write this schema version through the raw C API"},
                    });
  return s;
}

std::uint8_t pattern(std::uint64_t seq, std::size_t i) { return static_cast<std::uint8_t>(seq * 131 + i * 7); }

template <msg::Topic T> void publish_foreign(Node& node, std::uint32_t version) {
  // A publisher of another build: same service triple, other schema version, no myoflow runtime help.
  const Params& p = node.params();
  iox_pub_options_t o;
  iox_pub_options_init(&o);
  iox_pub_storage_t storage;
  iox_pub_t pub = iox_pub_init(&storage, "myoflow", p.str("topic").c_str(), msg::TypeTraits<T>::name, &o);
  node.ready();
  for (int i = 0; i < 100 && !iox_pub_has_subscribers(pub); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto count = p.integer("count");
  for (std::int64_t i = 0; i < count; ++i) {
    void* chunk = nullptr;
    if (iox_pub_loan_aligned_chunk(pub, &chunk, sizeof(T), alignof(T)) != AllocationResult_SUCCESS) continue;
    auto* m = static_cast<T*>(chunk);
    start_trace(m->hdr, 1, now_ns(), -1, node.stage_id(), now_ns());
    m->hdr.schema_version = version;
    m->hdr.seq = static_cast<std::uint64_t>(i);
    iox_pub_publish_chunk(pub, chunk);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  iox_pub_deinit(pub);
}

template <msg::Topic T> void pub(Node& node) {
  const Params& p = node.params();
  if (const auto v = p.integer("foreign_version"); v != 0) return publish_foreign<T>(node, static_cast<std::uint32_t>(v));
  auto out = node.publisher<T>("topic");
  node.ready();
  if (!node.await_subscribers(out, 10)) throw Error(Exit::unavailable, "no subscriber on '{}'", p.str("topic"));
  const auto count = static_cast<std::uint64_t>(p.integer("count"));
  log::info("'{}' has a subscriber: publishing {} messages", p.str("topic"), count);  // tests wait for this line
  const double rate = p.real("rate_hz");
  const std::int64_t t0 = now_ns();
  for (std::uint64_t i = 0; i < count && node.running();) {
    if (rate > 0) sleep_until_ns(t0 + static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / rate));
    auto m = out.loan();
    if (!m) {  // pool momentarily empty: try again, these tests count transport loss only
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    const std::uint64_t seq = out.counters().messages;
    for (std::size_t b = 0; b < sizeof m->data; ++b) m->data[b] = pattern(seq, b);
    start_trace(m->hdr, 7, now_ns(), static_cast<std::int32_t>(i % 11), node.stage_id(), now_ns());
    if (i + 1 == count) m->hdr.flags |= msg::flag_end_of_stream;
    std::move(m).publish();
    ++i;
  }
  fmt::print("published={} dropped={} elapsed_ms={:.1f} shm={} loan={}\n", out.counters().messages,
             out.counters().dropped, static_cast<double>(now_ns() - t0) / 1e6, out.counters().shared_memory ? 1 : 0,
             out.counters().loaned ? 1 : 0);
}

template <msg::Topic T> void sub(Node& node) {
  const Params& p = node.params();
  auto in = node.subscriber<T>("topic");
  node.ready();
  const auto delay = std::chrono::milliseconds(p.integer("take_delay_ms"));
  const std::int64_t deadline = now_ns() + static_cast<std::int64_t>(p.real("timeout_s") * 1e9);
  bool in_order = true, intact = true, end = false;
  std::uint64_t last_seq = 0, received = 0;
  while (node.running() && !end && now_ns() < deadline) {
    node.wait(50'000'000);
    while (auto m = in.take()) {
      if (received > 0 && m->hdr.seq <= last_seq) in_order = false;
      last_seq = m->hdr.seq;
      ++received;
      for (std::size_t b = 0; b < sizeof m->data; ++b)
        if (m->data[b] != pattern(m->hdr.seq, b)) {
          intact = false;
          break;
        }
      end = (m->hdr.flags & msg::flag_end_of_stream) != 0;
      if (delay.count() > 0) std::this_thread::sleep_for(delay);
      if (end) break;
    }
  }
  const auto& c = in.counters();
  fmt::print("received={} gaps={} out_of_order={} in_order={} intact={} end={} version_mismatch={} shm={} loan={}\n",
             received, c.seq.gaps(), c.seq.out_of_order(), in_order ? 1 : 0, intact ? 1 : 0, end ? 1 : 0,
             c.version_mismatch, c.shared_memory ? 1 : 0, c.loaned ? 1 : 0);
}

template <msg::Topic T> void run_role(Node& node) {
  const std::string& role = node.params().str("role");
  if (role == "pub") return pub<T>(node);
  if (role == "sub") return sub<T>(node);
  throw Error(Exit::usage, "role={} is not one of pub, sub", role);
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
  return run_stage(argc, argv, "myoflow-test-peer", "Publisher or subscriber of the integration tests.", specs(), run);
}
