#include "myoflow/sink/latency_report.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

TEST_SUITE("sink.latency_report") {

TEST_CASE("per-stage, per-hop and end-to-end latency come from the trace alone") {
  sink::LatencyReport r;
  r.name_stage(1, "ingest");
  for (int i = 0; i < 100; ++i) {
    msg::Header a{}, b{};
    const std::int64_t t = 1'000'000 * i;
    start_trace(a, 1, t, -1, 1, t);
    finish_trace(a, 1, t + 20'000);
    continue_trace(b, a, 2, t + 70'000);
    finish_trace(b, 2, t + 75'000);
    r.record(b, t + 115'000);
  }
  CHECK(r.messages() == 100);
  CHECK(r.depth() == 2);
  CHECK(r.compute(0).quantile(0.5) == 20'000);
  CHECK(r.hop(0).quantile(0.5) == 50'000);
  CHECK(r.compute(1).quantile(0.5) == 5'000);
  CHECK(r.hop(1).quantile(0.5) == 40'000);
  CHECK(r.end_to_end().quantile(0.5) == 115'000);
  const std::string t = r.table("sink");
  CHECK(t.find("compute  ingest") != std::string::npos);
  CHECK(t.find("hop      stage 2 -> sink") != std::string::npos);
}

}  // TEST_SUITE
