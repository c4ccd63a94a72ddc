#include "myoflow/relabel/multiple_vote.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../support/fixtures.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::relabel;

namespace {

// "mv_half_window" under "parameters" in relabel/manifest.json (no JSON library: a key search).
std::size_t manifest_half_window() {
  std::ifstream f(test::fixtures_dir() + "/relabel/manifest.json");
  REQUIRE_MESSAGE(f.good(), "cannot open relabel/manifest.json under ", test::fixtures_dir());
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str(), key = "\"mv_half_window\":";
  const auto at = text.find(key, text.find("\"parameters\""));
  REQUIRE(at != std::string::npos);
  return static_cast<std::size_t>(std::strtoul(text.c_str() + at + key.size(), nullptr, 10));
}

// MV on every sequence of a fixture set on its own, compared element for element with *_mv.npy; the
// failure names the set, sequence and first differing index.
void check_mv(const std::string& name) {
  const auto p = test::fixture("relabel/" + name + "_probs.npy");
  REQUIRE(p.dtype == "<f4");
  REQUIRE(p.shape.size() == 2);
  const std::size_t n = p.shape[0], classes = p.shape[1];
  const std::vector<float> probs(p.values.begin(), p.values.end());  // exact: the values were float32
  std::vector<std::size_t> offsets;
  for (double v : test::fixture("relabel/" + name + "_offsets.npy").values) offsets.push_back(static_cast<std::size_t>(v));
  const auto e = test::fixture("relabel/" + name + "_mv.npy");
  REQUIRE(e.shape.size() == 1);
  REQUIRE(e.shape[0] == n);
  const std::vector<std::int32_t> want(e.values.begin(), e.values.end());
  const std::size_t h = manifest_half_window();
  REQUIRE(h == 20);
  std::size_t bad_sequences = 0;
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    const std::size_t a = offsets[s], len = offsets[s + 1] - a;
    const auto got = multiple_vote_labels(probs.data() + a * classes, len, classes, h);
    REQUIRE(got.size() == len);
    for (std::size_t i = 0; i < len; ++i)
      if (got[i] != want[a + i]) {
        ++bad_sequences;
        FAIL_CHECK(name, " MV: sequence ", s, " (length ", len, ") first differs at index ", i, " (row ", a + i,
                   "): got ", got[i], ", expected ", want[a + i]);
        break;
      }
  }
  CHECK(bad_sequences == 0);
  CHECK(multiple_vote_labels(probs.data(), n, classes, offsets, h) == want);
}

// `count` rows of a softmax where `cls` gets p and the others share 1 - p.
void push_rows(std::vector<float>& probs, std::size_t classes, std::size_t count, std::size_t cls, double p) {
  const double rest = (1.0 - p) / static_cast<double>(classes - 1);
  for (std::size_t r = 0; r < count; ++r)
    for (std::size_t k = 0; k < classes; ++k) probs.push_back(static_cast<float>(k == cls ? p : rest));
}

// The exit code of the Error f throws (Exit::ok if none); its message goes to `what`.
template <class F> Exit error_code(F&& f, std::string* what = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (what != nullptr) *what = e.what();
    return e.code();
  }
  return Exit::ok;
}

}  // namespace

TEST_SUITE("relabel.multiple_vote") {

TEST_CASE("relabel MV matches the synth11 fixture exactly") { check_mv("synth11"); }
TEST_CASE("relabel MV matches the synth7 fixture exactly") { check_mv("synth7"); }
TEST_CASE("relabel MV matches the real11 ConvNet fixture exactly") { check_mv("real11"); }

TEST_CASE("relabel MV window is 20 before, the segment and 19 after, ties going to the first class") {
  // 50 rows of class 0 then 50 of class 1. At i = 50 the window [30, 70) holds 20 of each, the two
  // medians are equal and class 0 wins the tie; from i = 51 class 1 has the majority.
  std::vector<float> p;
  push_rows(p, 2, 50, 0, 0.9);
  push_rows(p, 2, 50, 1, 0.9);
  const auto got = multiple_vote_labels(p.data(), 100, 2);
  REQUIRE(got.size() == 100);
  for (std::size_t i = 0; i < 100; ++i) {
    INFO("segment ", i);
    CHECK(got[i] == (i <= 50 ? 0 : 1));
  }
  // A half-window of 5: window [45, 55) at i = 50 holds 5 and 5 (tie -> 0), [46, 56) at 51 holds 4 and 6.
  const auto h5 = multiple_vote_labels(p.data(), 100, 2, 5);
  CHECK(h5[49] == 0);
  CHECK(h5[50] == 0);
  CHECK(h5[51] == 1);
}

TEST_CASE("relabel MV labels every segment, also of sequences shorter than the window") {
  std::vector<float> p;
  push_rows(p, 3, 4, 2, 0.7);
  push_rows(p, 3, 3, 1, 0.7);
  const auto got = multiple_vote_labels(p.data(), 7, 3);
  CHECK(got == std::vector<std::int32_t>(7, 2));  // every window is the whole sequence: 4 rows of 2, 3 of 1
  const std::vector<std::size_t> cut{0, 4, 7};
  CHECK(multiple_vote_labels(p.data(), 7, 3, cut) == std::vector<std::int32_t>{2, 2, 2, 2, 1, 1, 1});
  CHECK(multiple_vote_labels(p.data(), 0, 3).empty());
}

TEST_CASE("relabel column medians follow NumPy with the mean of the two middle values for even counts") {
  // [row][class], 4 rows x 2 classes.
  const std::vector<double> rows{0.1, 4.0, 0.9, 1.0, 0.4, 2.0, 0.3, 3.0};
  std::vector<double> scratch(4), med(2);
  column_medians(rows.data(), 4, 2, scratch.data(), med.data());
  CHECK(med[0] == doctest::Approx(0.35).epsilon(1e-15));
  CHECK(med[1] == doctest::Approx(2.5).epsilon(1e-15));
  column_medians(rows.data(), 3, 2, scratch.data(), med.data());
  CHECK(med[0] == 0.4);
  CHECK(med[1] == 2.0);
  const std::vector<float> f{0.25f, 0.5f};
  column_medians(f.data(), 1, 2, scratch.data(), med.data());
  CHECK(med[0] == 0.25);
  CHECK(med[1] == 0.5);
  const std::vector<double> tie{0.2, 0.7, 0.7, 0.1};
  CHECK(argmax(tie.data(), tie.size()) == 1);
}

TEST_CASE("relabel MV rejects bad input with an Error") {
  std::vector<float> p;
  push_rows(p, 3, 5, 0, 0.8);
  CHECK(error_code([&] { multiple_vote_labels(p.data(), 5, 3, 0); }) == Exit::usage);
  CHECK(error_code([&] { multiple_vote_labels(p.data(), 5, 0); }) == Exit::data);
  auto bad = p;
  bad[4] = std::numeric_limits<float>::quiet_NaN();
  CHECK(error_code([&] { multiple_vote_labels(bad.data(), 5, 3); }) == Exit::data);
  bad[4] = -std::numeric_limits<float>::infinity();
  CHECK(error_code([&] { multiple_vote_labels(bad.data(), 5, 3); }) == Exit::data);
  const std::vector<std::size_t> short_offsets{0, 4};
  CHECK(error_code([&] { multiple_vote_labels(p.data(), 5, 3, short_offsets); }) == Exit::data);
  const std::vector<float> zeros(6, 0.0f);
  CHECK(error_code([&] { multiple_vote_labels(zeros.data(), 2, 3); }) == Exit::data);
}

}  // TEST_SUITE
