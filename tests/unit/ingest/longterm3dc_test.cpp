#include "myoflow/ingest/longterm3dc.hpp"

#include <doctest/doctest.h>

#include <random>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::test_data;

namespace {

std::string tree(const std::string& query) {
  return "longterm3dc:" + test_data("longterm3dc") + "?participant=0&cycles=0,1&gestures=0,1&" + query;
}

// Expected per-sample labels from runs (label, first sample), the last run to the end.
std::vector<std::int32_t> runs(std::size_t n, std::initializer_list<std::pair<std::int32_t, std::size_t>> r) {
  std::vector<std::int32_t> out(n, -2);
  std::vector<std::pair<std::int32_t, std::size_t>> v(r);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::size_t end = i + 1 < v.size() ? v[i + 1].second : n;
    for (std::size_t s = v[i].second; s < end; ++s) out[s] = v[i].first;
  }
  return out;
}

// The reference's segment-level rule, written independently: the labels of the whole windows
// (150/50) that it keeps, and -1 for those it discards.
std::vector<std::int32_t> reference_segment_labels(const std::vector<std::int64_t>& t, const std::vector<std::int64_t>& p,
                                                   const std::vector<std::int32_t>& g) {
  std::vector<std::int32_t> out;
  long pointer = -1;
  for (std::size_t start = 0; start + 150 <= t.size(); start += 50) {
    const std::int64_t stamp = t[start + 75];
    if (pointer + 1 < static_cast<long>(p.size()) && p[static_cast<std::size_t>(pointer + 1)] < stamp) ++pointer;
    out.push_back(pointer < 0 ? -1 : g[static_cast<std::size_t>(pointer)]);  // -1: discarded
  }
  return out;
}

std::int64_t iso(const char* s) {
  std::int64_t ns = 0;
  REQUIRE_MESSAGE(parse_iso8601_ns(s, ns), s);
  return ns;
}

}  // namespace

TEST_SUITE("ingest.longterm3dc") {

TEST_CASE("ISO-8601 times parse to ns since 1970 with either separator, a fraction and an offset") {
  CHECK(iso("1970-01-01T00:00:00") == 0);
  CHECK(iso("1970-01-02 00:00:01") == 86'401'000'000'000);
  CHECK(iso("2019-05-01 10:00:00.1305") == iso("2019-05-01T10:00:00.130500"));
  CHECK(iso("2019-05-01T10:00:00.130500") - iso("2019-05-01T10:00:00") == 130'500'000);
  CHECK(iso("2019-05-01T10:00:00.123456789") - iso("2019-05-01T10:00:00") == 123'456'789);
  CHECK(iso("2019-05-01T12:00:00+02:00") == iso("2019-05-01T10:00:00Z"));
  CHECK(iso("2019-05-01T07:30:00-0230") == iso("2019-05-01T10:00:00"));
  CHECK(iso("2020-02-29 23:59:59") + 1'000'000'000 == iso("2020-03-01 00:00:00"));
  CHECK(iso(" 2019-05-01 10:00:00\r") == iso("2019-05-01 10:00:00"));
  std::int64_t ns = 0;
  for (const char* bad : {"2019-02-29 10:00:00", "2019-05-01", "2019-05-01 10:00", "2019-05-01 10:00:00.",
                          "2019-05-01 10:00:00.1234567890", "2019-05-01 24:00:00", "2019-13-01 10:00:00",
                          "2019-05-01 10:00:00 x", "2019/05/01 10:00:00", ""}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_iso8601_ns(bad, ns));
  }
}

TEST_CASE("evaluation labels: segment stamped at its sample 75, one prompt per segment, strict <, -1 before") {
  // Sample s at time s (any unit). Stamps are 75, 125, 175, ...
  std::vector<std::int64_t> t(600);
  for (std::size_t s = 0; s < t.size(); ++s) t[s] = static_cast<std::int64_t>(s);
  SUBCASE("segments before the first prompt and the first 75 samples are -1") {
    const auto l = evaluation_labels(t, std::vector<std::int64_t>{130}, std::vector<std::int32_t>{4});
    CHECK(l == runs(600, {{-1, 0}, {4, 175}}));  // 130 < 175 (segment 2), not < 125
  }
  SUBCASE("a prompt equal to the stamp does not advance the pointer") {
    const auto l = evaluation_labels(t, std::vector<std::int64_t>{125}, std::vector<std::int32_t>{2});
    CHECK(l == runs(600, {{-1, 0}, {2, 175}}));
  }
  SUBCASE("two prompts within one hop advance one segment apart") {
    const auto l = evaluation_labels(t, std::vector<std::int64_t>{200, 210}, std::vector<std::int32_t>{7, 8});
    CHECK(l == runs(600, {{-1, 0}, {7, 225}, {8, 275}}));
  }
  SUBCASE("a prompt before the first sample labels from sample 75, not before") {
    const auto l = evaluation_labels(t, std::vector<std::int64_t>{-5}, std::vector<std::int32_t>{3});
    CHECK(l == runs(600, {{-1, 0}, {3, 75}}));
  }
  SUBCASE("without prompts every sample is -1") {
    CHECK(evaluation_labels(t, {}, {}) == std::vector<std::int32_t>(600, -1));
  }
  CHECK_THROWS_AS(evaluation_labels(t, std::vector<std::int64_t>{1, 2}, std::vector<std::int32_t>{1}), Error);
}

TEST_CASE("a window labelled by its centre sample carries exactly the reference's segment label (random prompts)") {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 150 + rng() % 2000;
    std::vector<std::int64_t> t(n);
    std::int64_t now = static_cast<std::int64_t>(rng() % 1000);
    for (auto& x : t) x = now += 1 + static_cast<std::int64_t>(rng() % 3);  // jittered clock
    std::vector<std::int64_t> p;
    std::vector<std::int32_t> g;
    std::int64_t pt = t.front() - 200 + static_cast<std::int64_t>(rng() % 400);
    for (std::size_t k = 0, m = rng() % 12; k < m; ++k) {
      p.push_back(pt += static_cast<std::int64_t>(rng() % 300));  // some prompts closer than a hop
      g.push_back(static_cast<std::int32_t>(rng() % 11));
    }
    const auto labels = evaluation_labels(t, p, g);
    const auto ref = reference_segment_labels(t, p, g);
    CAPTURE(trial);
    for (std::size_t k = 0; k < ref.size(); ++k) REQUIRE(labels[50 * k + 75] == ref[k]);
    for (std::size_t s = 0; s < std::min<std::size_t>(75, n); ++s) REQUIRE(labels[s] == -1);
    if (!p.empty())
      for (std::size_t s = 0; s < n; ++s)
        if (t[s] <= p.front()) REQUIRE(labels[s] == -1);  // nothing before the first prompt is labelled
  }
}

TEST_CASE("the synthetic tree reads its sessions by day: Training0, Evaluation0, Evaluation1, Training1, Evaluation2") {
  auto src = open_source(tree(""));
  CHECK(src->info().n_channels == 10);
  const auto recs = read_all(*src);
  REQUIRE(recs.size() == 11);
  const std::uint32_t sessions[] = {100, 100, 100, 100, 200, 201, 101, 101, 101, 101, 202};
  const std::uint32_t ids[] = {100000, 100001, 100100, 100101, 200000, 201000,
                               101000, 101001, 101100, 101101, 202000};
  for (std::size_t i = 0; i < 11; ++i) {
    CAPTURE(i);
    CHECK(recs[i].session_id == sessions[i]);
    CHECK(recs[i].recording_id == ids[i]);
  }
  // Training file of cycle c, gesture g on day d has 10 + 2c + g rows, label g.
  CHECK(recs[3].n_samples() == 13);
  CHECK(recs[3].labels == std::vector<std::int32_t>(13, 1));
  CHECK(recs[4].origin.ends_with("Evaluation0/3dc_EMG_gesture.txt"));
}

TEST_CASE("Evaluation0: the last len(EMG) timestamps are the samples' and the prompts label exactly") {
  const auto recs = read_all(*open_source(tree("session=evaluation0")));
  REQUIRE(recs.size() == 1);
  const Recording& r = recs[0];
  REQUIRE(r.n_samples() == 1000);
  // Prompts (ms after the first sample, gesture): 130.5 3, 323.5 0, 500.2 7, 510 10, 875 5.
  // - 130.5 < stamp 175 (segment 2), not < 125: segments 0-1 are -1.
  // - 323.5 < 325 only if sample i is at i ms, i.e. the 3 extra leading timestamps were dropped.
  // - 510 is already due at segment 9 (525) but waits for segment 10: one prompt per segment.
  // - 875 equals the stamp of segment 16 and is taken at segment 17 (925).
  // - the tail after the last whole window [850, 1000) is labelled by the same walk (975).
  CHECK(r.labels == runs(1000, {{-1, 0}, {3, 175}, {0, 325}, {7, 525}, {10, 575}, {5, 925}}));
}

TEST_CASE("Evaluation1 and Evaluation2: prompts before the first sample, after the last, and at time 0") {
  const auto recs = read_all(*open_source(tree("session=evaluation1,Evaluation2")));
  REQUIRE(recs.size() == 2);
  CHECK(recs[0].session_id == 201);
  CHECK(recs[0].labels == runs(300, {{-1, 0}, {1, 75}, {2, 125}}));
  CHECK(recs[1].session_id == 202);
  CHECK(recs[1].labels == runs(200, {{-1, 0}, {6, 75}}));
}

TEST_CASE("session names parse case-insensitively, wrong ones are usage errors, missing ones data errors") {
  CHECK(parse_longterm_session("Training3").session_id() == 103);
  CHECK(parse_longterm_session("evaluation5").session_id() == 205);
  CHECK(parse_longterm_session("evaluation5").day() == 2);
  CHECK(parse_longterm_session("EVALUATION5").folder() == "Evaluation5");
  CHECK(has(error_message(Exit::usage, [] { parse_longterm_session("test1"); }), "training<T>"));
  CHECK(has(error_message(Exit::usage, [] { parse_longterm_session("training"); }), "number"));
  CHECK(has(error_message(Exit::usage, [] { open_source(tree("session=training0,Training0")); }), "twice"));
  const auto m = error_message(Exit::data, [] { open_source(tree("session=evaluation9")); });
  CHECK(has(m, "Evaluation9: no such Long-term 3DC session folder"));
  CHECK(has(m, "Participant0 and Participant2"));
  CHECK(has(error_message(Exit::data, [] { open_source("longterm3dc:" + test_data("longterm3dc") + "?participant=0&session=training0&gestures=0"); }),
            "3dc_EMG_gesture_2_0.txt: no such Long-term 3DC training file"));
}

}  // TEST_SUITE
