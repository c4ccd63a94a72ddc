// The stability heuristic's lengths from the labelled calibration session (heuristic_rule.hpp):
// the paper's lengths back for its 5 s holds, shorter ones for shorter holds, look-back only when
// the calibration model trails a change of gesture; and SCADANN with these lengths and target
// batch-norm statistics runs without reading a target label.

#include <doctest/doctest.h>

#include <algorithm>
#include <initializer_list>
#include <random>
#include <vector>

#include "myoflow/adapt/heuristic_rule.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::adapt;

namespace {

// `runs` holds of `hold` segments each, one recording per hold, classes cycling over 8;
// predictions trail each change by `lag` segments (still the previous class).
struct Sequence {
  std::vector<std::int32_t> labels, recording, predicted;
};
Sequence holds_of(std::size_t runs, std::size_t hold, std::size_t lag, bool one_recording = false) {
  Sequence s;
  for (std::size_t r = 0; r < runs; ++r)
    for (std::size_t i = 0; i < hold; ++i) {
      const auto c = static_cast<std::int32_t>(r % 8);
      s.labels.push_back(c);
      s.recording.push_back(one_recording ? 0 : static_cast<std::int32_t>(r));
      s.predicted.push_back(i < lag ? static_cast<std::int32_t>((r + 7) % 8) : c);
    }
  return s;
}

constexpr std::size_t k_in = 8, k_classes = 3;

Dataset blobs(std::size_t runs, double shift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.6f);
  Dataset d;
  d.example_size = k_in;
  for (std::size_t r = 0; r < runs; ++r) {
    const auto c = static_cast<std::int32_t>(r % k_classes);
    for (int w = 0; w < 40; ++w) {
      for (std::size_t j = 0; j < k_in; ++j) {
        const double mean = j % k_classes == static_cast<std::size_t>(c) ? 2.0 : 0.0;
        const double offset = j % k_classes == 0 ? shift : 0.0;
        d.x.push_back(static_cast<float>(mean + static_cast<double>(noise(rng)) + offset));
      }
      d.y.push_back(c);
      d.recording.push_back(static_cast<std::int32_t>(r));
    }
  }
  return d;
}

}  // namespace

TEST_SUITE("adapt") {

TEST_CASE("heuristic rule: 5 s holds give the paper's lengths, with look-back when predictions trail") {
  // 3DC's 5 s recordings at 1000 Hz: 97 windows of 150 ms at a 50 ms hop; a 0.2 s lag.
  const Sequence s = holds_of(12, 97, 4);
  const CalibrationHolds h = calibration_holds(s.labels, s.recording, s.predicted);
  CHECK(h.runs == 12);
  CHECK(h.hold == 97);
  CHECK(h.lag == 4);
  const relabel::StabilityConfig c = heuristic_from_holds(h, 0.05, 0.15);
  CHECK(c.window == 30);
  CHECK(c.max_unstable == 40);
  CHECK(c.max_unstable_transition == 40);
  CHECK(c.look_back);
  CHECK(c.look_back_segments == 10);
  CHECK(c.threshold == doctest::Approx(0.65));
  // The same holds recorded in one stream (the label changes inside a recording).
  const Sequence one = holds_of(12, 97, 4, true);
  CHECK(calibration_holds(one.labels, one.recording, one.predicted).hold == 97);
}

TEST_CASE("heuristic rule: 1.5 s holds give shorter lengths, no lag gives no look-back") {
  const Sequence s = holds_of(16, 28, 0);  // kanoga's 1.5 s motion files: 28 windows
  const CalibrationHolds h = calibration_holds(s.labels, s.recording, s.predicted);
  CHECK(h.hold == 28);
  CHECK(h.lag == 0);
  const relabel::StabilityConfig c = heuristic_from_holds(h, 0.05, 0.15);
  CHECK(c.window == 9);        // 0.45 s
  CHECK(c.max_unstable == 12);  // 0.6 s
  CHECK(c.max_unstable_transition == 12);
  CHECK_FALSE(c.look_back);
  CHECK(c.look_back_segments == 3);
  // One hop of lag is below 0.1 s: still no look-back; a lag longer than the scaled look-back
  // widens it (to the lag, never above 0.5 s).
  CHECK_FALSE(heuristic_from_holds(calibration_holds(s.labels, s.recording, holds_of(16, 28, 1).predicted), 0.05, 0.15)
                    .look_back);
  const relabel::StabilityConfig lagging =
      heuristic_from_holds(calibration_holds(s.labels, s.recording, holds_of(16, 28, 6).predicted), 0.05, 0.15);
  CHECK(lagging.look_back);
  CHECK(lagging.look_back_segments == 6);
}

TEST_CASE("heuristic rule: longer holds and other hops keep the paper's lengths in seconds") {
  // 10 s holds: never longer than the paper's.
  CalibrationHolds h;
  h.hold = 200;
  h.lag = 0;
  relabel::StabilityConfig c = heuristic_from_holds(h, 0.05, 0.15);
  CHECK(c.window == 30);
  CHECK(c.max_unstable == 40);
  // 5 s holds at a 25 ms hop: the same seconds in twice the segments.
  h.hold = 195;
  c = heuristic_from_holds(h, 0.025, 0.15);
  CHECK(c.window == 60);
  CHECK(c.max_unstable == 80);
  CHECK(c.look_back_segments == 20);
  // Even-count median: the mean of the two middle runs.
  const std::vector<std::int32_t> labels = {0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<std::int32_t> rec(labels.size(), 0);
  CHECK(calibration_holds(labels, rec).hold == 5);
  CHECK(calibration_holds(labels, rec).lag == 0);
}

TEST_CASE("heuristic rule: errors") {
  CalibrationHolds h;
  CHECK_THROWS_AS(heuristic_from_holds(h, 0.05, 0.15), Error);  // no hold
  h.hold = 30;
  CHECK_THROWS_AS(heuristic_from_holds(h, 0.0, 0.15), Error);
  CHECK_THROWS_AS(heuristic_from_holds(h, 0.05, 0.0), Error);
  CHECK_THROWS_AS(calibration_holds({}, {}), Error);
  const std::vector<std::int32_t> a = {0, 1}, b = {0};
  CHECK_THROWS_AS(calibration_holds(a, b), Error);
  CHECK_THROWS_AS(calibration_holds(a, a, b), Error);
}

TEST_CASE("scadann with calibration lengths and target statistics runs and reads no target label") {
  model::TsdDnnConfig nc;
  nc.n_inputs = k_in;
  nc.n_classes = k_classes;
  nc.hidden = {16, 16};
  nc.seed = 3;
  const Dataset source = blobs(9, 0.0, 14), target = blobs(9, 1.0, 15);
  Dataset scrambled = target;
  std::mt19937_64 rng(3);
  std::shuffle(scrambled.y.begin(), scrambled.y.end(), rng);
  FitConfig f = fit_config(32);
  f.max_epochs = 6;
  f.lr = 0.01;
  model::TsdDnn base(nc);
  train_supervised(base, source, f);
  model::Network::Snapshot trained;
  base.snapshot(trained);
  CalibrationHolds holds;
  ScadannConfig c;
  c.heuristic = heuristic_from_calibration(source, base, 0.05, 0.15, {}, &holds);
  CHECK(holds.hold == 40);  // 2.1 s holds: 13, 17 segments
  CHECK(c.heuristic.window == 13);
  CHECK(c.heuristic.max_unstable == 17);
  c.dann.fit = f;
  c.fit = fit_config(32, 0.2);
  c.fit.max_epochs = 4;
  c.fit.lr = 0.01;
  c.bn_before_labels = c.bn_after = true;
  std::vector<model::Network::Snapshot> out;
  for (const auto step1 : {ScadannStep1::dann, ScadannStep1::vada_dirt_t}) {
    c.step1 = step1;
    c.vada.fit = c.dirt_t.fit = f;
    for (const Dataset* t : std::initializer_list<const Dataset*>{&target, &scrambled}) {
      model::TsdDnn net(nc);
      net.restore(trained);
      const ScadannResult r = scadann(net, source, *t, {}, c);
      CHECK(r.pseudo_labels.size() == target.size());
      CHECK(r.pseudo_labelled.size() > 0);
      out.emplace_back();
      net.snapshot(out.back());
    }
  }
  CHECK(out[0].values == out[1].values);
  CHECK(out[2].values == out[3].values);
  CHECK(out[0].values != out[2].values);
}

}  // TEST_SUITE
