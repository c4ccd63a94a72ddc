#include "myoflow/runtime/trace.hpp"

#include <doctest/doctest.h>

using namespace myoflow;
using namespace myoflow::runtime;

TEST_SUITE("runtime.trace") {

TEST_CASE("three stages give three compute times and three hops, the last one to the reader") {
  msg::Header a{}, b{}, c{};
  start_trace(a, 7, 900, 3, 1, 1000);
  CHECK(finish_trace(a, 1, 1010) == 10);
  continue_trace(b, a, 2, 1050);
  CHECK(finish_trace(b, 2, 1080) == 30);
  continue_trace(c, b, 3, 1200);
  CHECK(finish_trace(c, 3, 1201) == 1);
  CHECK(c.stream_id == 7);
  CHECK(c.source_time_ns == 900);
  CHECK(c.label == 3);
  CHECK(c.n_trace == 3);
  CHECK(compute_ns(c, 0) == 10);
  CHECK(compute_ns(c, 1) == 30);
  CHECK(hop_ns(c, 0, 0) == 40);
  CHECK(hop_ns(c, 1, 0) == 120);
  CHECK(hop_ns(c, 2, 1300) == 99);
  CHECK(hop_ns(c, 3, 1300) == -1);
}

TEST_CASE("finish_trace stamps only the stage's own open entry") {
  msg::Header h{};
  start_trace(h, 1, 0, -1, 5, 100);
  CHECK(finish_trace(h, 6, 200) == -1);
  CHECK(finish_trace(h, 5, 200) == 100);
  CHECK(finish_trace(h, 5, 300) == -1);  // already stamped
  CHECK(h.trace[0].t_out_ns == 200);
}

TEST_CASE("a full trace is carried over but not extended") {
  msg::Header h{};
  start_trace(h, 1, 0, -1, 1, 10);
  for (std::uint16_t s = 2; s <= msg::max_trace + 2; ++s) {
    msg::Header next{};
    continue_trace(next, h, s, 10 * s);
    h = next;
  }
  CHECK(h.n_trace == msg::max_trace);
  CHECK(h.trace[msg::max_trace - 1].stage_id == msg::max_trace);
}

}  // TEST_SUITE
