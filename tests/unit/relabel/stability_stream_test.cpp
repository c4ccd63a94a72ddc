#include "myoflow/relabel/stability_stream.hpp"
#include "myoflow/runtime/quantile.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "../support/fixtures.hpp"
#include "relabel_fixtures.hpp"
#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/relabel/stability.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::relabel;
using namespace myoflow::test;

namespace {

struct Delays {
  std::vector<std::size_t> decision;      // per decision: decided_at - last
  std::vector<std::size_t> first_label;   // per segment: rows until it first had a decision
  std::size_t relabels = 0, drops = 0, at_finish = 0;  // at_finish: windows decided by finish()
};

double quantile(std::vector<std::size_t> v, double q) { return static_cast<double>(runtime::nearest_rank_unsorted(v, q)); }

// Streams each sequence of a set row by row and compares the applied decisions with the offline
// labels and the fixture; checks that every decision is causal (decided by a row already seen).
void check_stream(const std::string& name, bool look_back) {
  const auto set = load_set(name);
  const auto cfg = fixture_config(set.classes, look_back);
  const auto want = load_labels(name + (look_back ? "_heuristic_lookback.npy" : "_heuristic_no_lookback.npy"), set.n);
  REQUIRE(want.size() == set.n);
  StabilityStream stream(set.classes, cfg);
  Delays d;
  std::size_t bad = 0;
  for (std::size_t s = 0; s + 1 < set.offsets.size(); ++s) {
    const std::size_t a = set.offsets[s], len = set.offsets[s + 1] - a;
    stream.reset();
    std::vector<Decision> all, now;
    std::vector<std::size_t> first(len, len);
    for (std::size_t i = 0; i < len; ++i) {
      now.clear();
      stream.push(set.probs.data() + (a + i) * set.classes, now);
      for (const auto& x : now) {
        CHECK(x.decided_at == i);
        CHECK(x.last <= i);
      }
      all.insert(all.end(), now.begin(), now.end());
    }
    now.clear();
    stream.finish(now);
    for (const auto& x : now) d.at_finish += x.last - x.first + 1;
    all.insert(all.end(), now.begin(), now.end());
    for (const auto& x : all) {
      d.decision.push_back(x.delay());
      d.relabels += x.kind == DecisionKind::relabeled ? 1 : 0;
      d.drops += x.kind == DecisionKind::dropped ? 1 : 0;
      for (std::size_t t = x.first; t <= x.last; ++t) first[t] = std::min(first[t], x.decided_at - t);
    }
    for (std::size_t t = 0; t < len; ++t) {
      CHECK_MESSAGE(first[t] < len, name, " sequence ", s, " segment ", t, " never decided");
      d.first_label.push_back(first[t]);
    }
    std::vector<std::int32_t> got(len, -1);
    relabel::apply(all, got);
    const auto offline = stability_labels(set.probs.data() + a * set.classes, len, set.classes, cfg);
    if (got != offline || !std::equal(got.begin(), got.end(), want.begin() + static_cast<std::ptrdiff_t>(a))) {
      ++bad;
      FAIL_CHECK(name, std::string(look_back ? " look-back" : " no look-back"), ": sequence ", s, " differs from offline");
    }
  }
  CHECK(bad == 0);
  const std::string mode = look_back ? " look-back" : " no look-back";
  MESSAGE(name, mode, ": ", d.decision.size(), " decisions (", d.relabels,
          " relabels, ", d.drops, " drops); delay of a decision in windows: p50 ", quantile(d.decision, 0.5), ", p99 ",
          quantile(d.decision, 0.99), ", max ", quantile(d.decision, 1.0), "; a window's first decision: p50 ",
          quantile(d.first_label, 0.5), ", p99 ", quantile(d.first_label, 0.99), ", max ", quantile(d.first_label, 1.0), " (", d.at_finish,
          " windows decided only at the end of their sequence, by the tail rule)");
}

void check_mv(const std::string& name) {
  const auto set = load_set(name);
  const auto h = static_cast<std::size_t>(manifest_parameter("mv_half_window"));
  const auto want = load_labels(name + "_mv.npy", set.n);
  MvStream stream(set.classes, h);
  std::vector<std::int32_t> got_all;
  std::size_t max_delay = 0;
  for (std::size_t s = 0; s + 1 < set.offsets.size(); ++s) {
    const std::size_t a = set.offsets[s], len = set.offsets[s + 1] - a;
    stream.reset();
    std::vector<Decision> all;
    for (std::size_t i = 0; i < len; ++i) stream.push(set.probs.data() + (a + i) * set.classes, all);
    stream.finish(all);
    for (const auto& x : all) max_delay = std::max(max_delay, x.delay());
    std::vector<std::int32_t> got(len, -1);
    relabel::apply(all, got);
    CHECK(got == multiple_vote_labels(set.probs.data() + a * set.classes, len, set.classes, h));
    got_all.insert(got_all.end(), got.begin(), got.end());
  }
  CHECK(got_all == want);
  CHECK(max_delay <= h - 1);
  MESSAGE(name, " MV: max decision delay ", max_delay, " windows");
}

}  // namespace

TEST_CASE("relabel stream equals the offline heuristic on synth11 without and with look-back") {
  check_stream("synth11", false);
  check_stream("synth11", true);
}
TEST_CASE("relabel stream equals the offline heuristic on synth7 without and with look-back") {
  check_stream("synth7", false);
  check_stream("synth7", true);
}
TEST_CASE("relabel stream equals the offline heuristic on the real11 ConvNet sequences without and with look-back") {
  check_stream("real11", false);
  check_stream("real11", true);
}
TEST_CASE("relabel MV stream equals offline MV on every fixture set") {
  check_mv("synth11");
  check_mv("synth7");
  check_mv("real11");
}

TEST_CASE("relabel stream buffers the first W rows, decides short sequences on finish and refuses rows after it") {
  StabilityConfig cfg;
  cfg.window = 5;
  StabilityStream s(3, cfg);
  const float stable[3] = {0.9f, 0.05f, 0.05f};
  std::vector<Decision> out;
  for (int i = 0; i < 4; ++i) s.push(stable, out);
  CHECK(out.empty());
  s.push(stable, out);
  REQUIRE(out.size() == 1);  // the W rows as one kept span, decided by the W-th row
  CHECK(out[0] == Decision{DecisionKind::kept, 0, 4, 0, 4});
  out.clear();
  s.push(stable, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].delay() == 0);
  s.finish(out);
  CHECK_THROWS_AS(s.push(stable, out), Error);
  s.reset();
  out.clear();
  s.push(stable, out);
  s.push(stable, out);
  CHECK(out.empty());
  s.finish(out);
  REQUIRE(out.size() == 1);
  CHECK(out[0] == Decision{DecisionKind::kept, 0, 1, 0, 1});
  const float bad[3] = {0.5f, -0.1f, 0.6f};
  StabilityStream t(3, cfg);
  CHECK_THROWS_AS(t.push(bad, out), Error);
}
