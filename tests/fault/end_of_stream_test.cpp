// The end of the stream gets through a full pool: with RouDi's SampleBlock pool smaller than a
// slow reader's queue, the filter's loans fail while the reader holds every chunk; the filter's
// end-of-stream marker is asked for again (Node::end_stream) until the reader frees one, and the
// reader ends on it instead of on its timeout. (Before Node::end_stream the filter stopped
// without sending it, as infer once did; every stage now forwards the end the same way.)

#include "fault.hpp"

#include "myoflow/runtime/roudi_config.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;
using namespace myoflow::runtime;
using namespace myoflow::test;

namespace {

// The default pools, with the one that holds a SampleBlock cut to `chunks`.
std::vector<Mempool> small_block_pool(std::uint32_t chunks) {
  std::vector<Mempool> pools = default_mempools();
  for (Mempool& m : pools)
    if (m.size >= sizeof(msg::SampleBlock)) {
      m.count = chunks;
      break;
    }
  return pools;
}

}  // namespace

TEST_SUITE("fault.end_of_stream") {

TEST_CASE("a stage's end-of-stream marker reaches a slow reader through an exhausted pool") {
  constexpr int count = 120;
  Graph g("fault-end-of-stream", small_block_pool(6));
  const std::string probe = bin("myoflow-fault-probe");
  // The reader's queue (64) outgrows the pool (6): while it sleeps, it holds every chunk.
  g.start("reader", {probe, "role=sub", "stage_id=3", "topic=filtered", "topic.depth=64", "take_delay_ms=25",
                     "timeout_s=20"});
  g.start("filter", {bin("myoflow-filter"), "stage_id=2", "in=raw", "out=filtered", "out.depth=64"});
  g.start("pub", {probe, "role=pub", "stage_id=1", "topic=raw", "topic.depth=64", "count=" + std::to_string(count),
                  "rate_hz=2000"});
  for (auto& [name, p] : g.stages) {
    const auto code = p.wait(120);
    REQUIRE_MESSAGE(code.has_value(), name << " did not end");
    CHECK_MESSAGE(*code == 0, name << ": " << read_file(g.dir + "/" + name + ".log"));
  }
  const std::string out = read_file(g.dir + "/reader.out");
  INFO("reader: " << out);
  // The pool did run out: the reader got fewer blocks than were published (the publisher's and
  // the filter's failed loans are counted drops on their ports).
  CHECK(std::stoull(match(out, R"(received=(\d+))")) < count);
  // And the end still came: the reader stopped on the marker, not on its 20 s timeout (the run takes about 3 s).
  CHECK(match(out, R"(end=(\d))") == "1");
}

}  // TEST_SUITE
