// Bad input of every text and array format: each case is a file under tests/data/ingest/bad/
// (made by tests/data/ingest/make_test_data.py) and must give Error(Exit::data) naming the file,
// the line (or element) and what is wrong; never a crash, never a silently shorter or shifted recording.

#include <doctest/doctest.h>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::test_data;

namespace {

std::string bad(const std::string& relative) { return test_data("ingest/bad/" + relative); }

// Reads the 3DC-format file of gesture g from the bad tree.
std::string bad_3dc_error(int g) {
  return error_message(Exit::data, [g] {
    open_source("3dc:" + bad("3dc") + "?participant=1&split=train&cycles=0&gestures=" + std::to_string(g))->next();
  });
}

std::string csv_error(const std::string& file, const std::string& query = "rate_hz=100") {
  return error_message(Exit::data, [&] { open_source("csv:" + bad("csv/" + file) + "?" + query); });
}

std::string npy_error(const std::string& file, const std::string& query = "rate_hz=100") {
  return error_message(Exit::data, [&] { open_source("npy:" + bad("npy/" + file) + "?" + query); });
}

std::string evaluation_error(int e) {
  return error_message(Exit::data, [e] {
    auto src = open_source("longterm3dc:" + bad("longterm3dc") + "?participant=0&session=evaluation" + std::to_string(e));
    src->next();
  });
}

}  // namespace

TEST_SUITE("ingest.bad_input") {

TEST_CASE("3DC files: every defect names the file and line, and says what to do") {
  const std::string f = "3dc_EMG_gesture_0_";
  SUBCASE("a line with 9 values at the end: truncated") {
    const auto m = bad_3dc_error(1);
    CHECK(has(m, f + "1.txt:3: expected 10 comma-separated values, found 9 (the file looks truncated)"));
    CHECK(has(m, "restore the file"));
  }
  SUBCASE("not a number") { CHECK(has(bad_3dc_error(2), f + "2.txt:2: column 2 (0-based): '12a' is not a number")); }
  SUBCASE("a decimal in an integer format") {
    CHECK(has(bad_3dc_error(3), f + "3.txt:2: column 4 (0-based): '1.5' is not an integer"));
  }
  SUBCASE("an empty file") { CHECK(has(bad_3dc_error(4), f + "4.txt: no data: the file is empty")); }
  SUBCASE("a last line cut in the middle") {
    CHECK(has(bad_3dc_error(5), f + "5.txt:3: expected 10 comma-separated values, found 4 (the file looks truncated)"));
  }
  SUBCASE("a blank line inside") {
    CHECK(has(bad_3dc_error(6), f + "6.txt:2: the line is blank, but data follows on line 3"));
  }
  SUBCASE("NaN") { CHECK(has(bad_3dc_error(7), f + "7.txt:1: column 3 (0-based): 'nan' is NaN or infinite")); }
  SUBCASE("beyond exact float32 integers") {
    CHECK(has(bad_3dc_error(8), f + "8.txt:2: column 7 (0-based): '99999999' is beyond +-2^24"));
  }
  SUBCASE("a trailing comma: one value too many") {
    CHECK(has(bad_3dc_error(10), f + "10.txt:2: expected 10 comma-separated values, found 11"));
  }
  SUBCASE("a missing file fails at open, before any data is read") {
    CHECK(has(error_message(Exit::data,
                            [] { open_source("3dc:" + bad("3dc") + "?participant=1&split=train&cycles=1&gestures=0"); }),
              "3dc_EMG_gesture_1_0.txt: no such 3DC EMG file"));
  }
}

TEST_CASE("3DC files: CRLF lines are the same data, a bad file does not stop the ones after it") {
  auto src = open_source("3dc:" + bad("3dc") + "?participant=1&split=train&cycles=0&gestures=9,1,0");
  const auto crlf = src->next();
  REQUIRE(crlf.has_value());
  CHECK_THROWS_AS(src->next(), Error);
  const auto good = src->next();
  REQUIRE(good.has_value());
  CHECK(crlf->samples == good->samples);
  CHECK(good->n_samples() == 3);
  CHECK_FALSE(src->next().has_value());
}

TEST_CASE("CSV files: NaN, Inf, column counts, text, emptiness, headers, range, labels, blank lines") {
  CHECK(has(csv_error("nan.csv"), "nan.csv:2: column 1 (0-based): 'NaN' is NaN or infinite"));
  CHECK(has(csv_error("inf.csv"), "inf.csv:2: column 2 (0-based): '-inf' is NaN or infinite"));
  const auto cols = csv_error("columns.csv");
  CHECK(has(cols, "columns.csv:3: expected 3 comma-separated values, found 2;"));
  CHECK(cols.find("truncated") == std::string::npos);  // line 3 of 4 is not the end
  CHECK(has(csv_error("text.csv"), "text.csv:2: column 1 (0-based): 'abc' is not a number"));
  CHECK(has(csv_error("empty.csv"), "empty.csv: no data: the file is empty"));
  const auto header = csv_error("header.csv");
  CHECK(has(header, "header.csv:1: column 0 (0-based): 'a' is not a number"));
  CHECK(has(header, "skip_rows="));
  CHECK(open_source("csv:" + bad("csv/header.csv") + "?rate_hz=100&skip_rows=1")->next()->n_samples() == 1);
  CHECK(has(csv_error("header.csv", "rate_hz=100&skip_rows=2"), "empty after the 2 skipped line(s)"));
  CHECK(has(csv_error("huge.csv"), "huge.csv:2: column 1 (0-based): '1e39' is beyond the float32 range"));
  CHECK(has(csv_error("label_fraction.csv", "rate_hz=100&label_column=last"),
            "label_fraction.csv:2: column 2 (0-based): label 2.5 is not an integer >= -1"));
  CHECK(has(csv_error("label_below.csv", "rate_hz=100&label_column=2"), "label_below.csv:2: column 2 (0-based): label -2"));
  CHECK(has(csv_error("blank_inside.csv"), "blank_inside.csv:2: the line is blank, but data follows on line 3"));
  CHECK(has(csv_error("missing.csv"), "missing.csv: cannot open"));
  CHECK(has(error_message(Exit::data, [] { open_source("csv:" + bad("csv") + "?rate_hz=1"); }), "is a folder"));
}

TEST_CASE("NPY files: non-finite values, label mismatches, shapes, emptiness and truncation") {
  CHECK(has(npy_error("nan_5x3_f4.npy"), "nan_5x3_f4.npy: sample 2 channel 1 is nan"));
  CHECK(has(npy_error("inf_5x3_f8.npy"), "inf_5x3_f8.npy: sample 4 channel 2 is inf"));
  const std::string emg = test_data("ingest/npy/emg_5x3_f4.npy");
  CHECK(has(error_message(Exit::data, [&] { open_source("npy:" + emg + "?rate_hz=1&labels=" + bad("npy/labels_4_i4.npy")); }),
            "labels_4_i4.npy: has shape (4) but"));
  CHECK(has(error_message(Exit::data,
                          [&] { open_source("npy:" + emg + "?rate_hz=1&labels=" + bad("npy/labels_fraction_5_f4.npy")); }),
            "labels_fraction_5_f4.npy: element 2 is 1.5, not an integer label"));
  CHECK(has(npy_error("three_d_2x2x2_f4.npy"), "has shape (2, 2, 2): expected 1-D (one channel) or 2-D"));
  CHECK(has(npy_error("empty_0x3_f4.npy"), "has shape (0, 3): no samples"));
  CHECK(has(npy_error("truncated_5x3_f4.npy"), "truncated_5x3_f4.npy: truncated"));
}

TEST_CASE("Long-term 3DC evaluation files: counts that disagree, bad times, bad gestures, a missing file") {
  CHECK(has(evaluation_error(0), "has 2 prompts but"));
  CHECK(has(evaluation_error(0), "gesture_asked.txt has 1 gestures"));
  CHECK(has(evaluation_error(1), "3dc_EMG_Timestamp_gesture.txt: has 150 timestamps but"));
  CHECK(has(evaluation_error(1), "has 200 samples"));
  CHECK(has(evaluation_error(2), "3dc_EMG_Timestamp_gesture.txt:6: '2019-05-01 10:00:00,003xyz' is not an ISO-8601"));
  CHECK(has(evaluation_error(3), "gesture_asked.txt:2: '3.5' is not a gesture index 0..10"));
  CHECK(has(evaluation_error(4), "gesture_asked.txt: no such Long-term 3DC evaluation file"));
}

}  // TEST_SUITE
