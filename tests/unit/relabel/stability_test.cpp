#include "myoflow/relabel/stability.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "../support/fixtures.hpp"
#include "relabel_fixtures.hpp"
#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/relabel/quality.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::relabel;
using namespace myoflow::test;

namespace {

// Runs the heuristic on every sequence of the set on its own and compares each with the expected
// array element for element; the failure names the set, sequence and first differing index.
void check_heuristic(const std::string& name, bool look_back) {
  const auto set = load_set(name);
  const auto cfg = fixture_config(set.classes, look_back);
  const auto want =
      load_labels(name + (look_back ? "_heuristic_lookback.npy" : "_heuristic_no_lookback.npy"), set.n);
  const std::string mode = look_back ? " look-back" : " no look-back";
  std::size_t bad_sequences = 0, kept = 0;
  for (std::size_t s = 0; s + 1 < set.offsets.size(); ++s) {
    const std::size_t a = set.offsets[s], len = set.offsets[s + 1] - a;
    const auto got = stability_labels(set.probs.data() + a * set.classes, len, set.classes, cfg);
    REQUIRE(got.size() == len);
    for (std::size_t i = 0; i < len; ++i) {
      if (got[i] != want[a + i]) {
        ++bad_sequences;
        FAIL_CHECK(name, mode, ": sequence ", s, " (length ", len,
                   ") first differs at index ", i, " (row ", a + i, "): got ", got[i], ", expected ", want[a + i]);
        break;
      }
    }
    for (std::size_t i = 0; i < len; ++i) kept += got[i] >= 0 ? 1 : 0;
  }
  CHECK(bad_sequences == 0);
  // The multi-sequence overload gives the same as one call per sequence.
  CHECK(stability_labels(set.probs.data(), set.n, set.classes, set.offsets, cfg) == want);
  MESSAGE(name, mode, ": ", set.offsets.size() - 1, " sequences, kept ", kept,
          " of ", set.n, " segments");
}

// ---- hand-made sequences ----

constexpr std::size_t k11 = 11;

// A softmax row: `cls` gets p, the other classes share 1 - p evenly.
void push_row(std::vector<float>& probs, std::size_t classes, std::size_t cls, double p) {
  const double rest = (1.0 - p) / static_cast<double>(classes - 1);
  for (std::size_t k = 0; k < classes; ++k) probs.push_back(static_cast<float>(k == cls ? p : rest));
}
void push_rows(std::vector<float>& probs, std::size_t classes, std::size_t count, std::size_t cls, double p) {
  for (std::size_t r = 0; r < count; ++r) push_row(probs, classes, cls, p);
}
// A confused row: class 1 at 0.30 (the argmax), class 2 at 0.28, the others share the rest.
void push_confused(std::vector<float>& probs, std::size_t count) {
  for (std::size_t r = 0; r < count; ++r)
    for (std::size_t k = 0; k < k11; ++k) probs.push_back(static_cast<float>(k == 1 ? 0.30 : k == 2 ? 0.28 : 0.42 / 9.0));
}

std::size_t rows(const std::vector<float>& probs, std::size_t classes) { return probs.size() / classes; }

void check_range(const std::vector<std::int32_t>& got, std::size_t first, std::size_t last, std::int32_t label) {
  for (std::size_t i = first; i < last; ++i) {
    INFO("segment ", i);
    CHECK(got[i] == label);
  }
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

TEST_SUITE("relabel.stability") {

TEST_CASE("relabel heuristic matches the synth11 fixture exactly without look-back, theta 0.65") {
  check_heuristic("synth11", false);
}
TEST_CASE("relabel heuristic matches the synth11 fixture exactly with look-back, theta 0.65") {
  check_heuristic("synth11", true);
}
TEST_CASE("relabel heuristic matches the synth7 fixture exactly without look-back, theta 0.85") {
  check_heuristic("synth7", false);
}
TEST_CASE("relabel heuristic matches the synth7 fixture exactly with look-back, theta 0.85") {
  check_heuristic("synth7", true);
}
TEST_CASE("relabel heuristic matches the real11 ConvNet fixture exactly without look-back, theta 0.65") {
  check_heuristic("real11", false);
}
TEST_CASE("relabel heuristic matches the real11 ConvNet fixture exactly with look-back, theta 0.65") {
  check_heuristic("real11", true);
}

TEST_CASE("relabel heuristic fixture thresholds are 0.65 for 11 classes and 0.85 for 7") {
  CHECK(fixture_config(11, false).threshold == doctest::Approx(0.65));
  CHECK(fixture_config(7, false).threshold == doctest::Approx(0.85));
  const StabilityConfig defaults;
  const auto from_manifest = fixture_config(11, true);
  CHECK(from_manifest.window == defaults.window);
  CHECK(from_manifest.max_unstable == defaults.max_unstable);
  CHECK(from_manifest.max_unstable_transition == defaults.max_unstable_transition);
  CHECK(from_manifest.look_back_segments == defaults.look_back_segments);
  CHECK(from_manifest.entropy_jump == defaults.entropy_jump);
}

TEST_CASE("relabel heuristic keeps a stable sequence whole with its own predictions") {
  std::vector<float> p;
  push_rows(p, k11, 50, 4, 0.9);
  const auto got = stability_labels(p.data(), rows(p, k11), k11, StabilityConfig{});
  REQUIRE(got.size() == 50);
  check_range(got, 0, 50, 4);
}

TEST_CASE("relabel heuristic keeps a 5-segment blip on the same gesture and relabels it to that gesture") {
  std::vector<float> p;
  push_rows(p, k11, 60, 0, 0.9);
  push_rows(p, k11, 5, 3, 0.9);  // instability at s = 60, resolved back to 0 at i = 89
  push_rows(p, k11, 60, 0, 0.9);
  for (bool look_back : {false, true}) {
    CAPTURE(look_back);
    StabilityConfig cfg;
    cfg.look_back = look_back;  // look-back never runs on a same-class resolution
    const auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
    check_range(got, 0, got.size(), 0);
  }
}

TEST_CASE("relabel heuristic keeps an instability resolved 39 segments after it starts and removes one at 40") {
  // 40 rows of class 0; from s = 40, u confused rows (argmax 1, renormalised median 0.3 or 0.6), then
  // class 1 at 0.9. The renormalised median of class 1 exceeds 0.65 once 16 of the last 30 rows are
  // confident, i.e. at i - s = u + 15 (u >= 14).
  const std::size_t s = 40;
  auto make = [&](std::size_t u) {
    std::vector<float> p;
    push_rows(p, k11, s, 0, 0.9);
    push_confused(p, u);
    push_rows(p, k11, 60, 1, 0.9);
    return p;
  };
  SUBCASE("u = 24: resolved at i - s = 39 < 40, kept and labelled 1") {
    const auto p = make(24);
    const auto got = stability_labels(p.data(), rows(p, k11), k11, StabilityConfig{});
    check_range(got, 0, s, 0);
    check_range(got, s, got.size(), 1);
  }
  SUBCASE("u = 25: resolved at i - s = 40, segments s .. s+40 removed, then stable 1") {
    const auto p = make(25);
    const auto got = stability_labels(p.data(), rows(p, k11), k11, StabilityConfig{});
    check_range(got, 0, s, 0);
    check_range(got, s, s + 41, -1);
    check_range(got, s + 41, got.size(), 1);
  }
  SUBCASE("u = 25 is kept when L_trans is 41, whatever L_same is") {
    const auto p = make(25);
    StabilityConfig cfg;
    cfg.max_unstable = 1;
    cfg.max_unstable_transition = 41;
    const auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
    check_range(got, s, got.size(), 1);
  }
  SUBCASE("u = 0: the earliest resolution is at i - s = 29, when the buffer first holds 30 rows") {
    auto p = make(0);
    StabilityConfig cfg;
    cfg.max_unstable_transition = 30;  // kept: 29 < 30
    CHECK(stability_labels(p.data(), rows(p, k11), k11, cfg)[s] == 1);
    cfg.max_unstable_transition = 29;  // removed: 29 is not < 29
    const auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
    check_range(got, s, s + 30, -1);
    check_range(got, s + 30, got.size(), 1);
  }
}

TEST_CASE("relabel heuristic keeps an open tail of 19 segments at theta 0.65 and removes one of 20") {
  // The tail is labelled with the WHOLE sequence's median class (0 here), not with its own class.
  for (std::size_t t : {std::size_t{19}, std::size_t{20}}) {
    CAPTURE(t);
    std::vector<float> p;
    push_rows(p, k11, 60, 0, 0.9);
    push_rows(p, k11, t, 5, 0.9);
    const auto got = stability_labels(p.data(), rows(p, k11), k11, StabilityConfig{});
    check_range(got, 0, 60, 0);
    check_range(got, 60, 60 + t, t == 19 ? 0 : -1);
  }
}

TEST_CASE("relabel heuristic keeps an open tail of 25 segments at theta 0.85 and removes one of 26") {
  constexpr std::size_t k7 = 7;
  for (std::size_t t : {std::size_t{25}, std::size_t{26}}) {
    CAPTURE(t);
    std::vector<float> p;
    push_rows(p, k7, 60, 2, 0.95);
    push_rows(p, k7, t, 6, 0.95);
    StabilityConfig cfg;
    cfg.threshold = 0.85;
    const auto got = stability_labels(p.data(), rows(p, k7), k7, cfg);
    check_range(got, 0, 60, 2);
    check_range(got, 60, 60 + t, t == 25 ? 2 : -1);
  }
}

TEST_CASE("relabel heuristic on a sequence shorter than the window keeps it only under W times theta") {
  std::vector<float> p;
  push_rows(p, k11, 10, 3, 0.9);
  push_rows(p, k11, 9, 7, 0.9);  // never resolvable: the buffer needs 30 rows
  auto got = stability_labels(p.data(), rows(p, k11), k11, StabilityConfig{});
  check_range(got, 0, 10, 3);
  check_range(got, 10, 19, 3);  // 9 < 19.5, labelled by the whole-sequence median
}

TEST_CASE("relabel look-back relabels from the segment before the entropy jump on a kept transition") {
  // 0..49 class 0 at 0.9 (H = 0.56 nats), 50..53 class 0 at 0.3 (H = 2.22), then class 1 at 0.9 from
  // s = 54. lo = 44; the first jump is between 49 and 50, so from = 49: 49..53 become 1, 44..48 stay 0.
  std::vector<float> p;
  push_rows(p, k11, 50, 0, 0.9);
  push_rows(p, k11, 4, 0, 0.3);
  push_rows(p, k11, 60, 1, 0.9);
  StabilityConfig cfg;
  cfg.look_back = true;
  auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
  check_range(got, 0, 49, 0);
  check_range(got, 49, got.size(), 1);
  cfg.look_back = false;
  got = stability_labels(p.data(), rows(p, k11), k11, cfg);
  check_range(got, 0, 54, 0);
  check_range(got, 54, got.size(), 1);
}

TEST_CASE("relabel look-back without an entropy jump relabels all 10 segments before the transition") {
  std::vector<float> p;
  push_rows(p, k11, 54, 0, 0.9);
  push_rows(p, k11, 60, 1, 0.9);
  StabilityConfig cfg;
  cfg.look_back = true;
  auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
  check_range(got, 0, 44, 0);
  check_range(got, 44, got.size(), 1);
  cfg.look_back_segments = 3;
  got = stability_labels(p.data(), rows(p, k11), k11, cfg);
  check_range(got, 0, 51, 0);
  check_range(got, 51, got.size(), 1);
}

TEST_CASE("relabel look-back leaves removed segments removed") {
  // A removed instability (40 .. 80: u = 25 as above) just before a kept transition at s = 85: of the
  // look-back range 75 .. 84, the removed 75 .. 80 stay -1 and the kept 81 .. 84 become 2.
  std::vector<float> p;
  push_rows(p, k11, 40, 0, 0.9);
  push_confused(p, 25);
  push_rows(p, k11, 20, 1, 0.9);  // resolved at 80 (i - s = 40): removed; stable 1 over 81 .. 84
  push_rows(p, k11, 60, 2, 0.9);  // transition at s = 85, resolved at 114, kept
  StabilityConfig cfg;
  cfg.look_back = true;
  const auto got = stability_labels(p.data(), rows(p, k11), k11, cfg);
  check_range(got, 0, 40, 0);
  check_range(got, 40, 81, -1);
  check_range(got, 81, got.size(), 2);
}

TEST_CASE("relabel heuristic runs each sequence of an offsets list on its own") {
  std::vector<float> p;
  push_rows(p, k11, 40, 0, 0.9);
  push_rows(p, k11, 40, 1, 0.9);
  const std::vector<std::size_t> offsets{0, 40, 80};
  StabilityConfig cfg;
  cfg.look_back = true;
  // Cut at 40, both halves are stable: nothing removed, no look-back across the cut.
  auto got = stability_labels(p.data(), 80, k11, offsets, cfg);
  check_range(got, 0, 40, 0);
  check_range(got, 40, 80, 1);
  // Whole: the second half is an instability resolved at 69, kept, and look-back relabels 30..39.
  got = stability_labels(p.data(), 80, k11, cfg);
  check_range(got, 0, 30, 0);
  check_range(got, 30, 80, 1);
  // The cut the training-session protocol uses: wherever the true label changes.
  const std::vector<std::int32_t> truth{3, 3, 3, 5, 5, 2};
  CHECK(label_run_offsets(truth.data(), truth.size()) == std::vector<std::size_t>{0, 3, 5, 6});
  CHECK(label_run_offsets(truth.data(), 0) == std::vector<std::size_t>{0, 0});
}

TEST_CASE("relabel heuristic gives the same labels from float and double inputs") {
  const auto set = load_set("real11");
  const std::vector<double> wide(set.probs.begin(), set.probs.end());
  StabilityConfig cfg;
  cfg.look_back = true;
  CHECK(stability_labels(wide.data(), set.n, set.classes, set.offsets, cfg) ==
        stability_labels(set.probs.data(), set.n, set.classes, set.offsets, cfg));
}

TEST_CASE("relabel quality counts kept segments and the accuracy of their labels") {
  const std::vector<std::int32_t> pseudo{0, 0, -1, 1, 2, -1}, truth{0, 1, 1, 1, 1, 1};
  const auto q = pseudo_label_quality(pseudo.data(), truth.data(), pseudo.size());
  CHECK(q.total == 6);
  CHECK(q.kept == 4);
  CHECK(q.correct == 2);
  CHECK(q.retention() == doctest::Approx(4.0 / 6.0));
  CHECK(q.accuracy() == doctest::Approx(0.5));
  CHECK(pseudo_label_quality(pseudo.data(), truth.data(), 0).accuracy() == 0.0);
}

TEST_CASE("relabel stability config from seconds gives 30, 40 and 10 segments at a 50 ms hop") {
  const auto cfg = stability_config_from_seconds(1.5, 2.0, 0.5, 0.05, 0.85, true);
  CHECK(cfg.window == 30);
  CHECK(cfg.max_unstable == 40);
  CHECK(cfg.max_unstable_transition == 40);
  CHECK(cfg.look_back_segments == 10);
  CHECK(cfg.threshold == 0.85);
  CHECK(cfg.look_back);
  const auto c25 = stability_config_from_seconds(1.5, 2.0, 0.5, 0.025, 0.65, false);
  CHECK(c25.window == 60);
  CHECK(c25.max_unstable == 80);
  CHECK(c25.look_back_segments == 20);
  CHECK(error_code([] { stability_config_from_seconds(1.5, 2.0, 0.5, 0.0, 0.65, false); }) == Exit::usage);
  CHECK(error_code([] { stability_config_from_seconds(0.01, 2.0, 0.5, 0.05, 0.65, false); }) == Exit::usage);
  CHECK(error_code([] { stability_config_from_seconds(1.5, -2.0, 0.5, 0.05, 0.65, false); }) == Exit::usage);
  CHECK(error_code([] { stability_config_from_seconds(1.5, 2.0, 0.5, 0.05, 1.0, false); }) == Exit::usage);
}

TEST_CASE("relabel heuristic rejects bad input with an Error and returns nothing for 0 segments") {
  std::vector<float> p;
  push_rows(p, k11, 5, 0, 0.9);
  const StabilityConfig ok;
  CHECK(stability_labels(p.data(), 0, k11, ok).empty());
  CHECK(stability_labels(static_cast<const float*>(nullptr), 0, k11, ok).empty());
  CHECK(error_code([&] { stability_labels(p.data(), 5, 0, ok); }) == Exit::data);
  CHECK(error_code([&] { stability_labels(static_cast<const float*>(nullptr), 5, k11, ok); }) == Exit::data);
  auto bad = p;
  bad[13] = std::numeric_limits<float>::quiet_NaN();
  std::string what;
  CHECK(error_code([&] { stability_labels(bad.data(), 5, k11, ok); }, &what) == Exit::data);
  CHECK(what.find("row 1 class 2 is nan") != std::string::npos);
  bad[13] = std::numeric_limits<float>::infinity();
  CHECK(error_code([&] { stability_labels(bad.data(), 5, k11, ok); }) == Exit::data);
  bad[13] = -0.5f;
  CHECK(error_code([&] { stability_labels(bad.data(), 5, k11, ok); }) == Exit::data);
  for (double theta : {0.0, 1.0, -0.2, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(theta);
    StabilityConfig cfg;
    cfg.threshold = theta;
    CHECK(error_code([&] { stability_labels(p.data(), 5, k11, cfg); }, &what) == Exit::usage);
    CHECK(what.find("threshold") != std::string::npos);
  }
  StabilityConfig w0;
  w0.window = 0;
  CHECK(error_code([&] { stability_labels(p.data(), 5, k11, w0); }) == Exit::usage);
  StabilityConfig jump;
  jump.entropy_jump = -1.0;
  CHECK(error_code([&] { stability_labels(p.data(), 5, k11, jump); }) == Exit::usage);
  // Offsets that do not describe the 5 rows.
  const std::vector<std::vector<std::size_t>> bad_offsets{{0}, {0, 4}, {1, 5}, {0, 3, 2, 5}, {0, 6}};
  for (const auto& o : bad_offsets) {
    CAPTURE(o.size());
    CHECK(error_code([&] { stability_labels(p.data(), 5, k11, o, ok); }) == Exit::data);
  }
}

}  // TEST_SUITE
