#include "myoflow/ingest/dataset_3dc.hpp"

#include <doctest/doctest.h>

#include <set>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::test_data;

namespace {
std::string mini_3dc(const std::string& query) { return "3dc:" + test_data("3dc") + "?participant=1&" + query; }
bool ends_with(const std::string& s, const std::string& tail) { return s.size() >= tail.size() && s.ends_with(tail); }
}  // namespace

TEST_SUITE("ingest.3dc") {

TEST_CASE("the mini 3DC tree yields 8 recordings in split, cycle, gesture order with ids, labels and lengths") {
  auto src = open_source(mini_3dc("cycles=0,1&gestures=0,1"));
  CHECK(src->info().n_channels == 10);
  CHECK(src->info().sample_rate_hz == 1000.0);
  REQUIRE(src->info().n_recordings == 8);
  const auto recs = read_all(*src);
  REQUIRE(recs.size() == 8);
  const char* names[] = {"train/EMG/3dc_EMG_gesture_0_0.txt", "train/EMG/3dc_EMG_gesture_0_1.txt",
                         "train/EMG/3dc_EMG_gesture_1_0.txt", "train/EMG/3dc_EMG_gesture_1_1.txt",
                         "test/EMG/3dc_EMG_gesture_0_0.txt",  "test/EMG/3dc_EMG_gesture_0_1.txt",
                         "test/EMG/3dc_EMG_gesture_1_0.txt",  "test/EMG/3dc_EMG_gesture_1_1.txt"};
  const std::uint32_t ids[] = {0, 1, 100, 101, 1000, 1001, 1100, 1101};
  // The files are the first 20 + 5 * (2 * cycle + gesture) lines of the real Participant1 files.
  const std::size_t lengths[] = {20, 25, 30, 35, 20, 25, 30, 35};
  for (std::size_t i = 0; i < 8; ++i) {
    CAPTURE(i);
    CHECK(ends_with(recs[i].origin, names[i]));
    CHECK(recs[i].session_id == (i < 4 ? 0u : 1u));
    CHECK(recs[i].recording_id == ids[i]);
    CHECK(recs[i].n_samples() == lengths[i]);
    CHECK(recs[i].labels == std::vector<std::int32_t>(lengths[i], static_cast<std::int32_t>(i % 2)));
  }
  // First line of train 0_0 and last of train 1_1, as in the files.
  const float first[] = {77, -878, 62, -17, -11, -21, 38, 66, 182, 15};
  for (std::uint32_t c = 0; c < 10; ++c) CHECK(recs[0].at(0, c) == first[c]);
  const float last[] = {85, 3677, 24, 38, 54, 50, 64, 21, -73, -10};
  for (std::uint32_t c = 0; c < 10; ++c) CHECK(recs[3].at(34, c) == last[c]);
}

TEST_CASE("a last line with a newline and one without read the same way") {
  // train 1_1 ends with a newline, the others (as in the dataset) do not: 35 rows either way.
  const Recording with_nl = read_3dc_file(test_data("3dc/Participant1/train/EMG/3dc_EMG_gesture_1_1.txt"), 0, 101, 1);
  const Recording without = read_3dc_file(test_data("3dc/Participant1/test/EMG/3dc_EMG_gesture_1_1.txt"), 1, 1101, 1);
  CHECK(with_nl.n_samples() == 35);
  CHECK(without.n_samples() == 35);
}

TEST_CASE("lists select and order: split=test, gestures=1,0 gives gesture 1 before 0 in each cycle") {
  const auto recs = read_all(*open_source(mini_3dc("split=test&cycles=1,0&gestures=1,0")));
  REQUIRE(recs.size() == 4);
  CHECK(recs[0].recording_id == 1101);
  CHECK(recs[1].recording_id == 1100);
  CHECK(recs[2].recording_id == 1001);
  CHECK(recs[3].recording_id == 1000);
}

TEST_CASE("shuffled keeps sessions and cycles in place and is the same for the same seed") {
  auto ids = [](const std::string& q) {
    std::vector<std::uint32_t> v;
    for (const auto& r : read_all(*open_source(mini_3dc(q)))) v.push_back(r.recording_id);
    return v;
  };
  const auto a = ids("cycles=0,1&gestures=0,1&order=shuffled&seed=5");
  CHECK(a == ids("cycles=0,1&gestures=0,1&order=shuffled&seed=5"));
  REQUIRE(a.size() == 8);
  for (std::size_t i = 0; i < 8; i += 2) {  // each (split, cycle) pair holds its two gestures
    CHECK(a[i] / 100 == a[i + 1] / 100);
    CHECK(std::set<std::uint32_t>{a[i] % 100, a[i + 1] % 100} == std::set<std::uint32_t>{0, 1});
  }
  // Over 16 seeds some order differs from the protocol's.
  bool differs = false;
  for (int seed = 1; seed <= 16; ++seed)
    differs |= ids("cycles=0,1&gestures=0,1&order=shuffled&seed=" + std::to_string(seed)) !=
               ids("cycles=0,1&gestures=0,1");
  CHECK(differs);
  // shuffled-all mixes cycles but never the two splits.
  const auto all = ids("cycles=0,1&gestures=0,1&order=shuffled-all&seed=3");
  for (std::size_t i = 0; i < 8; ++i) CHECK(all[i] / 1000 == (i < 4 ? 0u : 1u));
}

TEST_CASE("channels= and rate_hz= that contradict the dataset are data errors") {
  CHECK(has(error_message(Exit::data, [] { open_source(mini_3dc("cycles=0&gestures=0&channels=8")); }),
            "channels=8 contradicts the 3DC data, which has 10 channels"));
  CHECK(has(error_message(Exit::data, [] { open_source(mini_3dc("cycles=0&gestures=0&rate_hz=2000")); }),
            "sampled at 1000 Hz"));
  CHECK(open_source(mini_3dc("cycles=0&gestures=0&channels=10&rate_hz=1000"))->info().n_recordings == 2);
}

TEST_CASE("a wrong selection is a usage error, a missing file or folder is a data error naming it") {
  CHECK(has(error_message(Exit::usage, [] { open_source("3dc:" + test_data("3dc")); }), "participant= is required"));
  CHECK(has(error_message(Exit::usage, [] { open_source(mini_3dc("gestures=11")); }), "gesture 11"));
  CHECK(has(error_message(Exit::usage, [] { open_source(mini_3dc("split=val")); }), "split 'val'"));
  CHECK(has(error_message(Exit::usage, [] { open_source(mini_3dc("cycles=10")); }), "0..9"));
  // The mini tree has cycles 0-1 and gestures 0-1 only: the default selection names a missing file.
  const auto m = error_message(Exit::data, [] { open_source(mini_3dc("")); });
  CHECK(has(m, "3dc_EMG_gesture_0_2.txt: no such 3DC EMG file"));
  CHECK(has(error_message(Exit::data, [] { open_source("3dc:" + test_data("3dc") + "?participant=2"); }),
            "Participant2: no such 3DC participant folder"));
  CHECK(has(error_message(Exit::data, [] { open_source("3dc:" + test_data("no-such-root") + "?participant=1"); }),
            "no such 3DC dataset root folder"));
  // Participant1 of the bad tree has no test/ folder.
  CHECK(has(error_message(Exit::data,
                          [] { open_source("3dc:" + test_data("ingest/bad/3dc") + "?participant=1&split=test"); }),
            "no such 3DC split folder"));
}

}  // TEST_SUITE
