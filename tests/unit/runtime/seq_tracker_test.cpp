#include "myoflow/runtime/seq_tracker.hpp"

#include <doctest/doctest.h>

using myoflow::runtime::SeqTracker;

TEST_SUITE("runtime.seq_tracker") {

TEST_CASE("a gap-free sequence counts no gaps, whatever seq the stream starts at") {
  SeqTracker t;
  for (std::uint64_t s = 40; s < 140; ++s) CHECK(t.observe(1, s).missing == 0);
  CHECK(t.gaps() == 0);
  CHECK(t.out_of_order() == 0);
}

TEST_CASE("a jump from 9 to 13 counts 3 missing messages") {
  SeqTracker t;
  for (std::uint64_t s = 0; s < 10; ++s) t.observe(1, s);
  CHECK(t.observe(1, 13).missing == 3);
  CHECK(t.observe(1, 14).missing == 0);
  CHECK(t.gaps() == 3);
}

TEST_CASE("a duplicate is out of order, not a gap") {
  SeqTracker t;
  t.observe(1, 5);
  t.observe(1, 6);
  CHECK(t.observe(1, 6).out_of_order);
  CHECK(t.observe(1, 3).out_of_order);
  CHECK(t.out_of_order() == 2);
  CHECK(t.gaps() == 0);
}

TEST_CASE("a publisher that restarts at seq 0 counts one restart and one gap, and is followed from there") {
  SeqTracker t;
  t.observe(1, 5);
  t.observe(1, 6);
  const auto r = t.observe(1, 0);  // a killed stage, respawned
  CHECK(r.restarted);
  CHECK_FALSE(r.out_of_order);
  CHECK(r.missing == 1);
  CHECK(t.observe(1, 1).missing == 0);
  CHECK(t.restarts() == 1);
  CHECK(t.gaps() == 1);
  CHECK(t.out_of_order() == 0);
}

TEST_CASE("streams are tracked apart") {
  SeqTracker t;
  t.observe(1, 0);
  t.observe(2, 100);
  CHECK(t.observe(1, 1).missing == 0);
  CHECK(t.observe(2, 102).missing == 1);
  CHECK(t.gaps() == 1);
}

}  // TEST_SUITE

TEST_SUITE("runtime.seq_tracker") {

TEST_CASE("the first message of a stream is flagged, and losses known elsewhere can be added") {
  SeqTracker t;
  CHECK(t.observe(3, 5).first);
  CHECK_FALSE(t.observe(3, 6).first);
  t.add_missing(5);  // e.g. the transport's queue overflowed before seq 5 was taken
  CHECK(t.gaps() == 5);
}

}  // TEST_SUITE
