#include "myoflow/sink/accuracy_report.hpp"

#include <doctest/doctest.h>

using namespace myoflow;

TEST_SUITE("sink.accuracy_report") {

TEST_CASE("one session: totals and per-version accuracy, no session lines") {
  sink::AccuracyReport r;
  for (int i = 0; i < 10; ++i) r.record(7, 1, 2, i < 8 ? 2 : 3);  // v1: 8 of 10 right
  for (int i = 0; i < 10; ++i) r.record(7, 2, 2, i < 9 ? 2 : -1);  // v2: 9 of 10, one undecided
  r.record(7, 2, -1, 4);                                            // served, not labelled
  CHECK(r.total().windows == 21);
  CHECK(r.total().labelled == 20);
  CHECK(r.total().correct == 17);
  CHECK(r.total().undecided == 1);
  CHECK(r.versions().at(1).accuracy() == doctest::Approx(0.8));
  CHECK(r.versions().at(2).windows == 11);
  const std::string t = r.lines();
  MESSAGE(t);
  // The lines the integration tests read are unchanged in their leading part.
  CHECK(t.find("model version 1: 10 windows (80.00 % right over 10 labelled)\n") != std::string::npos);
  CHECK(t.find("model version 2: 11 windows (90.00 % right over 10 labelled)\n") != std::string::npos);
  CHECK(t.find("accuracy 85.00 % over 20 windows with a ground-truth label (1 without a decision)\n") != std::string::npos);
  CHECK(t.find("session ") == std::string::npos);
  // The first "accuracy ... %" in the text is the total (infer_test reads the first one).
  CHECK(t.find("accuracy ") == t.find("accuracy 85.00 %"));
}

TEST_CASE("several sessions: one line per session, in arrival order, with the versions that served it") {
  sink::AccuracyReport r;
  for (int i = 0; i < 4; ++i) r.record(3, 1, 0, i < 2 ? 0 : 1);   // session 3: v1, 2 of 4
  for (int i = 0; i < 6; ++i) r.record(3, 2, 0, 0);               //            v2, 6 of 6
  for (int i = 0; i < 5; ++i) r.record(1, 2, 1, i < 4 ? 1 : 0);   // session 1: v2, 4 of 5
  for (int i = 0; i < 2; ++i) r.record(2, 3, -1, 0);              // session 2: no labels
  CHECK(r.sessions() == std::vector<std::uint32_t>{3, 1, 2});
  CHECK(r.session(3).accuracy() == doctest::Approx(0.8));
  CHECK(r.session(2).accuracy() < 0);
  CHECK(r.session_versions(3).size() == 2);
  CHECK(r.session_versions(1).at(2).correct == 4);
  const std::string t = r.lines();
  MESSAGE(t);
  const auto s3 = t.find("session 3: 10 windows, accuracy 80.00 % over 10 labelled; served by v1 4 (50.00 %), v2 6 (100.00 %)\n");
  const auto s1 = t.find("session 1: 5 windows, accuracy 80.00 % over 5 labelled; served by v2 5 (80.00 %)\n");
  const auto s2 = t.find("session 2: 2 windows; served by v3 2\n");
  REQUIRE(s3 != std::string::npos);
  REQUIRE(s1 != std::string::npos);
  REQUIRE(s2 != std::string::npos);
  CHECK(s3 < s1);
  CHECK(s1 < s2);
  CHECK(t.find("accuracy 80.00 % over 15 windows with a ground-truth label") < s3);
  CHECK(t.find("model version 3: 2 windows\n") != std::string::npos);
}

TEST_CASE("nothing recorded: nothing printed") {
  sink::AccuracyReport r;
  CHECK(r.lines().empty());
  CHECK(r.total().accuracy() < 0);
}

}  // TEST_SUITE
