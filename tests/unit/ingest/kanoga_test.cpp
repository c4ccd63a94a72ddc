#include "myoflow/ingest/kanoga.hpp"

#include <doctest/doctest.h>

#include <set>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::shared_data;
using myoflow::test::test_data;

namespace {
std::string mini(const std::string& query) {
  return "kanoga:" + test_data("kanoga") + "?subject=1&trials=1,2&motions=1,2&" + query;
}
}  // namespace

TEST_SUITE("ingest.kanoga") {

TEST_CASE("the mini Kanoga tree yields days found, then trials, then motions, label = motion - 1") {
  auto src = open_source(mini(""));
  CHECK(src->info().n_channels == 8);
  CHECK(src->info().sample_rate_hz == 200.0);
  const auto recs = read_all(*src);
  REQUIRE(recs.size() == 8);
  const std::uint32_t ids[] = {1101, 1102, 1201, 1202, 2101, 2102, 2201, 2202};
  for (std::size_t i = 0; i < 8; ++i) {
    CAPTURE(i);
    CHECK(recs[i].session_id == (i < 4 ? 1u : 2u));
    CHECK(recs[i].recording_id == ids[i]);
    CHECK(recs[i].n_samples() == 6);
    CHECK(recs[i].labels == std::vector<std::int32_t>(6, static_cast<std::int32_t>(i % 2)));
  }
  CHECK(recs[0].origin.ends_with("sub1/day1/D1M1T1.csv"));
  // The first row of D1M1T1.csv, parsed as double and rounded to float32.
  CHECK(recs[0].at(0, 0) == static_cast<float>(0.0018529));
  CHECK(recs[0].at(0, 7) == static_cast<float>(0.00062593));
  // D2M2T1.csv (day 2, trial 1, motion 2): -0.024769, ... 0.031508
  CHECK(recs[5].origin.ends_with("sub1/day2/D2M2T1.csv"));
  CHECK(recs[5].at(0, 0) == static_cast<float>(-0.024769));
  CHECK(recs[5].at(0, 7) == static_cast<float>(0.031508));
}

TEST_CASE("day= selects and orders days, shuffled permutes the motions of each trial only") {
  const auto recs = read_all(*open_source(mini("day=2,1")));
  REQUIRE(recs.size() == 8);
  CHECK(recs.front().session_id == 2);
  CHECK(recs.back().session_id == 1);
  auto ids = [](const std::string& q) {
    std::vector<std::uint32_t> v;
    for (const auto& r : read_all(*open_source(mini(q)))) v.push_back(r.recording_id);
    return v;
  };
  const auto s = ids("order=shuffled&seed=9");
  CHECK(s == ids("order=shuffled&seed=9"));
  for (std::size_t i = 0; i < 8; i += 2) {
    CHECK(s[i] / 100 == s[i + 1] / 100);  // same day and trial
    CHECK(std::set<std::uint32_t>{s[i] % 100, s[i + 1] % 100} == std::set<std::uint32_t>{1, 2});
  }
}

TEST_CASE("missing days, a wrong subject and contradicting parameters are refused") {
  CHECK(has(error_message(Exit::data, [] { open_source(mini("day=3")); }), "day3: no such Kanoga day folder"));
  CHECK(has(error_message(Exit::data, [] { open_source("kanoga:" + test_data("kanoga") + "?subject=1&day=1&motions=1-3"); }), "D1M3T1.csv: no such Kanoga file"));
  CHECK(has(error_message(Exit::data, [] { open_source("kanoga:" + test_data("kanoga") + "?subject=4"); }),
            "sub4: no such Kanoga subject folder"));
  CHECK(has(error_message(Exit::data, [] { open_source(mini("rate_hz=1000")); }), "sampled at 200 Hz"));
  CHECK(has(error_message(Exit::usage, [] { open_source("kanoga:" + test_data("kanoga") + "?subject=1&motions=0"); }), "motion 0"));
  CHECK(has(error_message(Exit::usage, [] { open_source("kanoga:" + test_data("kanoga")); }), "subject= is required"));
}

TEST_CASE("the real subset, when present: sub1 day 1 is 32 files of 300 rows") {
  const std::string root = shared_data();
  if (root.empty()) return;  // a fresh clone has only the mini tree
  const auto recs = read_all(*open_source("kanoga:" + root + "/longterm-myo-kanoga2020?subject=1&day=1"));
  REQUIRE(recs.size() == 32);
  for (const auto& r : recs) CHECK(r.n_samples() == 300);
}

}  // TEST_SUITE
