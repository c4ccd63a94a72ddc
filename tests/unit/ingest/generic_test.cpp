#include "myoflow/ingest/generic.hpp"

#include <doctest/doctest.h>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::test_data;

namespace {
Recording one(const std::string& uri) {
  auto src = open_source(uri);
  REQUIRE(src->info().n_recordings == 1);
  auto r = src->next();
  REQUIRE(r.has_value());
  CHECK_FALSE(src->next().has_value());
  return *r;
}
}  // namespace

TEST_SUITE("ingest.generic") {

TEST_CASE("CSV with a label column: CRLF lines and a trailing blank line read as 3 channels x 8 samples") {
  // Row i: 0.5 i, -0.25 i, 0.001 i^2, label i / 4.
  const std::string f = test_data("ingest/csv/three_channels_labelled.csv");
  for (const std::string col : {"label_column=last", "label_column=3"}) {
    CAPTURE(col);
    const Recording r = one("csv:" + f + "?rate_hz=500&channels=3&session=4&recording=4007&" + col);
    CHECK(r.n_channels == 3);
    CHECK(r.sample_rate_hz == 500.0);
    CHECK(r.session_id == 4);
    CHECK(r.recording_id == 4007);
    REQUIRE(r.n_samples() == 8);
    for (std::size_t i = 0; i < 8; ++i) {
      const auto x = static_cast<double>(i);
      CHECK(r.at(i, 0) == static_cast<float>(0.5 * x));
      CHECK(r.at(i, 1) == static_cast<float>(-0.25 * x));
      CHECK(static_cast<double>(r.at(i, 2)) == doctest::Approx(1e-3 * x * x).epsilon(1e-6));
      CHECK(r.labels[i] == static_cast<std::int32_t>(i / 4));
    }
  }
}

TEST_CASE("CSV without a label column: every column a channel, the label= for all samples") {
  const Recording r = one("csv:" + test_data("ingest/csv/three_channels_labelled.csv") + "?rate_hz=500&label=6");
  CHECK(r.n_channels == 4);
  CHECK(r.labels == std::vector<std::int32_t>(8, 6));
  const Recording u = one("csv:" + test_data("ingest/csv/three_channels_labelled.csv") + "?rate_hz=500");
  CHECK(u.labels == std::vector<std::int32_t>(8, -1));
}

TEST_CASE("tab-separated with a header line and the label first") {
  const Recording r =
      one("csv:" + test_data("ingest/csv/tab_header.tsv") + "?rate_hz=100&delimiter=tab&skip_rows=1&label_column=0");
  CHECK(r.n_channels == 2);
  REQUIRE(r.n_samples() == 5);
  CHECK(r.at(3, 0) == 3.0f);
  CHECK(r.at(3, 1) == static_cast<float>(0.375));
  CHECK(r.labels == std::vector<std::int32_t>{0, 1, 0, 1, 0});
}

TEST_CASE("CSV parameters that contradict the file, or are missing, are refused") {
  const std::string f = test_data("ingest/csv/three_channels_labelled.csv");
  CHECK(has(error_message(Exit::data, [&] { one("csv:" + f + "?rate_hz=500&channels=4&label_column=last"); }),
            "three_channels_labelled.csv:1: has 3 channel columns besides label column 3, but channels=4"));
  CHECK(has(error_message(Exit::data, [&] { one("csv:" + f + "?rate_hz=500&label_column=4"); }),
            "label_column=4 (0-based) but the line has 4 columns"));
  CHECK(has(error_message(Exit::usage, [&] { one("csv:" + f); }), "rate_hz= is required"));
  CHECK(has(error_message(Exit::usage, [&] { one("csv:" + f + "?rate_hz=0"); }), "positive sample rate"));
  CHECK(has(error_message(Exit::usage, [&] { one("csv:" + f + "?rate_hz=5&delimiter=pipe"); }), "delimiter=pipe"));
  CHECK(has(error_message(Exit::usage, [&] { one("csv:" + f + "?rate_hz=5&label=1&label_column=3"); }), "not both"));
  CHECK(has(error_message(Exit::usage, [&] { one("csv:?rate_hz=5"); }), "give the CSV file"));
}

TEST_CASE("NPY: sample-major float32, channel-major float64 and 1-D read to the same layout") {
  // Value of sample s, channel c: 10 s + c + 0.5.
  const Recording a = one("npy:" + test_data("ingest/npy/emg_5x3_f4.npy") + "?rate_hz=250&labels=" +
                          test_data("ingest/npy/labels_5_i4.npy"));
  const Recording b =
      one("npy:" + test_data("ingest/npy/emg_3x5_channel_major_f8.npy") + "?rate_hz=250&layout=channel-major&label=2");
  for (const Recording* r : {&a, &b}) {
    CHECK(r->n_channels == 3);
    CHECK(r->sample_rate_hz == 250.0);
    REQUIRE(r->n_samples() == 5);
    for (std::size_t s = 0; s < 5; ++s)
      for (std::uint32_t c = 0; c < 3; ++c) CHECK(r->at(s, c) == static_cast<float>(10 * s + c) + 0.5f);
  }
  CHECK(a.labels == std::vector<std::int32_t>{-1, 0, 0, 2, 2});
  CHECK(b.labels == std::vector<std::int32_t>(5, 2));
  const Recording c = one("npy:" + test_data("ingest/npy/one_channel_f4.npy") + "?rate_hz=100&channels=1");
  CHECK(c.n_channels == 1);
  CHECK(c.samples == std::vector<float>{1, 2, 3, 4});
}

TEST_CASE("NPY parameters that contradict the array are refused") {
  const std::string f = test_data("ingest/npy/emg_5x3_f4.npy");
  CHECK(has(error_message(Exit::data, [&] { one("npy:" + f + "?rate_hz=250&channels=5"); }),
            "i.e. 3 channels as sample-major, but channels=5"));
  // The same array read the other way has 5 channels of 3 samples.
  CHECK(one("npy:" + f + "?rate_hz=250&channels=5&layout=channel-major").n_samples() == 3);
  CHECK(has(error_message(Exit::usage, [&] { one("npy:" + f); }), "rate_hz= is required"));
  CHECK(has(error_message(Exit::usage, [&] { one("npy:" + f + "?rate_hz=1&layout=rows"); }), "layout=rows"));
  CHECK(has(error_message(Exit::data, [&] { one("npy:" + test_data("ingest/npy/missing.npy") + "?rate_hz=1"); }),
            "missing.npy: cannot open"));
}

}  // TEST_SUITE
