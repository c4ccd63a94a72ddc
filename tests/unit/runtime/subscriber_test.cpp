// What an input does with messages it must not pass on, checked through the backend-independent
// half of a subscriber (detail::SubscriberCore) over a port that hands out prepared messages:
// another schema version and a repeated seq are refused and counted; a gap is counted and the
// message passed on; a stage's own refusal counts with them.

#include <deque>

#include <doctest/doctest.h>

#include "myoflow/runtime/transport.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

struct Message {
  msg::Header hdr{};
};

// A port whose queue the test fills; it records what was given back.
class QueuePort final : public detail::SubscriberPort {
 public:
  std::deque<Message> queue;
  std::vector<std::uint64_t> released;  // seq of every message given back
  const void* take() noexcept override {
    if (queue.empty()) return nullptr;
    taken_.push_back(queue.front());
    queue.pop_front();
    return &taken_.back();
  }
  void release(const void* sample) noexcept override { released.push_back(static_cast<const Message*>(sample)->hdr.seq); }
  bool lost_messages() noexcept override { return false; }

 private:
  std::deque<Message> taken_;  // stable addresses
};

struct Input {
  detail::SubscriberCore core;
  QueuePort* port;
  Input() {
    auto p = std::make_unique<QueuePort>();
    port = p.get();
    core.port = std::move(p);
    core.counters = std::make_shared<PortCounters>();
    core.counters->topic = "test_in";
    core.counters->input = true;
  }
  void push(std::uint64_t seq, std::uint32_t version = msg::schema_version, std::uint32_t stream = 1) {
    Message m;
    m.hdr.schema_version = version;
    m.hdr.stream_id = stream;
    m.hdr.seq = seq;
    port->queue.push_back(m);
  }
  // Seqs of the messages take() passes on, in order (each released as a stage would).
  std::vector<std::uint64_t> drain() {
    std::vector<std::uint64_t> out;
    while (const void* p = core.take()) {
      out.push_back(static_cast<const Message*>(p)->hdr.seq);
      core.port->release(p);
    }
    return out;
  }
};

}  // namespace

TEST_SUITE("runtime.subscriber") {

TEST_CASE("a message of another schema version is refused, counted as dropped and as a version mismatch") {
  Input in;
  in.push(0);
  in.push(1, msg::schema_version + 1);
  in.push(2);
  CHECK(in.drain() == std::vector<std::uint64_t>{0, 2});
  CHECK(in.core.counters->version_mismatch == 1);
  CHECK(in.core.counters->dropped == 1);
  CHECK(in.core.counters->messages == 2);
  CHECK(in.port->released.size() == 3);  // the refused one was given back too
}

TEST_CASE("the same seq twice: the second is refused, counted as dropped and out of order, not a gap") {
  Input in;
  for (std::uint64_t s : {0, 1, 2, 2, 3}) in.push(s);
  CHECK(in.drain() == std::vector<std::uint64_t>{0, 1, 2, 3});
  CHECK(in.core.counters->dropped == 1);
  CHECK(in.core.counters->seq.out_of_order() == 1);
  CHECK(in.core.counters->seq.gaps() == 0);
}

TEST_CASE("a gap of 3 messages is counted and the message after it passed on") {
  Input in;
  for (std::uint64_t s : {0, 1, 5, 6}) in.push(s);
  CHECK(in.drain() == std::vector<std::uint64_t>{0, 1, 5, 6});
  CHECK(in.core.counters->seq.gaps() == 3);
  CHECK(in.core.counters->dropped == 0);
}

TEST_CASE("a publisher restarting at seq 0 is passed on, not refused as a duplicate") {
  Input in;
  for (std::uint64_t s : {0, 1, 2, 0, 1}) in.push(s);
  CHECK(in.drain() == std::vector<std::uint64_t>{0, 1, 2, 0, 1});
  CHECK(in.core.counters->dropped == 0);
}

TEST_CASE("a stage's own refusal counts with the transport's in dropped") {
  Input in;
  in.push(0);
  in.push(0, msg::schema_version + 1);
  in.drain();
  Subscriber<msg::SampleBlock> sub(std::make_unique<detail::SubscriberCore>(std::move(in.core)));
  sub.refuse();
  CHECK(sub.counters().dropped == 2);
}

}  // TEST_SUITE
