// A subscriber slower than its publisher (drop-oldest, the default policy): its queue stays
// bounded, everything it loses is counted as a gap, a normal subscriber of the same topic loses
// nothing, and the publisher is not slowed down: it refuses no loan, is not paced by the slow
// reader, and its own loan+publish time stays what it is with a normal subscriber only.
// The comparison is within one test, on the same machine, with a generous bound: a 2-core
// machine shared with builds has noisy tails, so only medians are compared.

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

struct PubResult {
  std::uint64_t published = 0, dropped = 0;
  double elapsed_ms = 0, p50_ns = 0;
};
struct SubResult {
  std::uint64_t received = 0, gaps = 0;
  bool end = false;
};

SubResult sub_result(const std::string& out) {
  return {std::stoull(match(out, R"(received=(\d+))")), std::stoull(match(out, R"(gaps=(\d+))")),
          match(out, R"(end=(\d))") == "1"};
}

constexpr int count = 1500;
constexpr int rate_hz = 500;
constexpr int slow_delay_ms = 10;  // the slow reader takes 100 messages/s of the 500/s published

// One run: a publisher, a normal subscriber and, if asked, a slow one on topic `topic`.
PubResult run(Graph& g, const std::string& topic, bool with_slow, SubResult& normal, SubResult& slow) {
  const std::string tag = with_slow ? "-with-slow" : "-alone";
  // The normal subscriber's queue holds half a second (a healthy reader on a busy 2-core machine
  // is descheduled for tens of milliseconds at times); the slow one's 16 messages.
  auto args = [&](std::vector<std::string> a, int depth) {
    a.insert(a.begin(), bin("myoflow-fault-probe"));
    a.insert(a.end(), {"topic=" + topic, "topic.depth=" + std::to_string(depth), "topic.overflow=drop-oldest"});
    return a;
  };
  g.start("normal" + tag, args({"role=sub", "stage_id=2", "timeout_s=60"}, 256));
  if (with_slow)
    g.start("slow" + tag,
            args({"role=sub", "stage_id=3", "timeout_s=90", "take_delay_ms=" + std::to_string(slow_delay_ms)}, 16));
  g.start("pub" + tag,
          args({"role=pub", "stage_id=1", "count=" + std::to_string(count), "rate_hz=" + std::to_string(rate_hz)}, 16));
  for (auto& [name, p] : g.stages) {
    if (name.find(tag) == std::string::npos) continue;
    const auto code = p.wait(120);
    REQUIRE_MESSAGE(code.has_value(), name << " did not end");
    REQUIRE_MESSAGE(*code == 0, name << ": " << read_file(g.dir + "/" + name + ".log"));
  }
  normal = sub_result(read_file(g.dir + "/normal" + tag + ".out"));
  if (with_slow) slow = sub_result(read_file(g.dir + "/slow" + tag + ".out"));
  const std::string out = read_file(g.dir + "/pub" + tag + ".out");
  return {std::stoull(match(out, R"(published=(\d+))")), std::stoull(match(out, R"(dropped=(\d+))")),
          std::stod(match(out, R"(elapsed_ms=([0-9.]+))")), std::stod(match(out, R"(publish_p50_ns=(\d+))"))};
}

}  // namespace

TEST_SUITE("fault.slow_subscriber") {

TEST_CASE("a slow subscriber loses counted messages from a bounded queue and the publisher is not slowed") {
  Graph g("fault-slow-subscriber");
  SubResult normal_alone, normal_with_slow, slow, unused;
  const PubResult alone = run(g, "slow_a", false, normal_alone, unused);
  const PubResult with_slow = run(g, "slow_b", true, normal_with_slow, slow);
  INFO("publish p50 alone " << alone.p50_ns << " ns, with a slow subscriber " << with_slow.p50_ns << " ns; elapsed "
                            << alone.elapsed_ms << " / " << with_slow.elapsed_ms << " ms; slow received " << slow.received
                            << ", gaps " << slow.gaps);
  MESSAGE("publish p50: " << alone.p50_ns << " ns with a normal subscriber, " << with_slow.p50_ns
                          << " ns with a slow one too; the slow one received " << slow.received << " of " << count);

  // The publisher: every message published, no loan refused, in both runs.
  for (const PubResult* r : {&alone, &with_slow}) {
    CHECK(r->published == count);
    CHECK(r->dropped == 0);
  }
  // The normal subscriber loses nothing, with or without the slow one beside it.
  for (const SubResult* s : {&normal_alone, &normal_with_slow}) {
    CHECK(s->received == count);
    CHECK(s->gaps == 0);
    CHECK(s->end);
  }
  // The slow one: its queue is bounded (an unbounded one would deliver everything, late), what
  // it lost is exactly what it counted as gaps, and the end of the stream still reaches it.
  CHECK(slow.end);
  CHECK(slow.received < count / 2);
  CHECK(slow.received + slow.gaps == count);
  // Not paced by the slow reader: it would need count * 10 ms = 15 s to take everything.
  CHECK(with_slow.elapsed_ms < count * slow_delay_ms / 2.0);
  // The publisher's own median loan+publish time does not move by more than noise: a generous bound.
  CHECK(with_slow.p50_ns <= 4 * alone.p50_ns + 20'000);
}

}  // TEST_SUITE
