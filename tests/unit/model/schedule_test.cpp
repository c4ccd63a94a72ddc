// ReduceLROnPlateau (PyTorch's rule, mode min, rel threshold), early stopping and the seeded
// shuffle / split (schedule.hpp).

#include <doctest/doctest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "myoflow/model/schedule.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::model;

TEST_SUITE("model.schedule") {

TEST_CASE("ReduceLROnPlateau drops the lr on the 6th epoch without a relative improvement of 1e-4") {
  // Epoch 0 sets best 1.0; epochs 1-6 do not improve (bad 1..6): drop at epoch 6 (6 > patience 5).
  // Epoch 7: 0.99995 is not < 1.0 * (1 - 1e-4), bad 1. Epoch 8: 0.9 improves (bad 0); epochs
  // 9-14 do not: drop at epoch 14. Then 0.8 at epoch 15 improves, 16-21 do not: drop at 21.
  std::vector<double> losses{1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.99995, 0.9};
  for (int i = 0; i < 6; ++i) losses.push_back(0.95);
  losses.push_back(0.8);
  for (int i = 0; i < 6; ++i) losses.push_back(0.79995);
  ReduceLROnPlateau sched(1.0);
  std::vector<std::size_t> drops;
  for (std::size_t e = 0; e < losses.size(); ++e)
    if (sched.step(losses[e])) drops.push_back(e);
  CHECK(drops == std::vector<std::size_t>{6, 14, 21});
  CHECK(sched.lr() == doctest::Approx(0.008).epsilon(1e-12));
  CHECK(sched.best() == 0.8);
  CHECK(sched.bad_epochs() == 0);
}

TEST_CASE("ReduceLROnPlateau keeps the lr when the reduction is below eps, and honours cooldown") {
  ReduceLROnPlateau tiny(1e-8);
  bool changed = false;
  for (int e = 0; e < 7; ++e) changed = tiny.step(1.0) || changed;
  CHECK_FALSE(changed);  // 1e-8 - 2e-9 = 8e-9 is not > eps 1e-8
  CHECK(tiny.lr() == 1e-8);

  PlateauConfig cfg;
  cfg.patience = 1;
  cfg.cooldown = 2;
  ReduceLROnPlateau cool(1.0, cfg);
  std::vector<int> drops;
  for (int e = 0; e < 10; ++e)
    if (cool.step(1.0)) drops.push_back(e);
  // Epoch 0 best; 1, 2 bad -> drop at 2; cooldown epochs 3, 4 reset bad; 5, 6 bad -> drop at 6; 9 none yet.
  CHECK(drops == std::vector<int>{2, 6});

  CHECK_THROWS_AS(ReduceLROnPlateau(0.0), Error);
  PlateauConfig bad;
  bad.factor = 1.0;
  CHECK_THROWS_AS(ReduceLROnPlateau(1.0, bad), Error);
}

TEST_CASE("early stopping stops after 10 epochs without improvement and keeps the best epoch") {
  std::vector<double> losses{5.0, 4.0, 3.0};
  for (int i = 0; i < 12; ++i) losses.push_back(3.5);
  EarlyStopping stop;  // patience 10
  std::int64_t stopped_at = -1;
  for (std::size_t e = 0; e < losses.size(); ++e)
    if (stop.step(losses[e])) {
      stopped_at = static_cast<std::int64_t>(e);
      break;
    }
  CHECK(stopped_at == 12);  // epochs 3..12 are the 10 without improvement
  CHECK(stop.best_epoch() == 2);
  CHECK(stop.best() == 3.0);
  CHECK(stop.stopped());

  EarlyStopping late(3);
  for (const double l : {2.0, 2.0, 2.0, 1.0, 1.0, 1.0}) CHECK_FALSE(late.step(l));
  CHECK(late.step(1.0));
  CHECK(late.best_epoch() == 3);
  CHECK_THROWS_AS(EarlyStopping(0), Error);
}

TEST_CASE("seeded shuffle is a deterministic permutation") {
  std::vector<std::size_t> a(1000), b(1000), c(1000);
  std::iota(a.begin(), a.end(), std::size_t{0});
  b = a;
  c = a;
  shuffle(a, std::uint64_t{42});
  shuffle(b, std::uint64_t{42});
  shuffle(c, std::uint64_t{43});
  CHECK(a == b);
  CHECK(a != c);
  std::vector<std::size_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::size_t> identity(1000);
  std::iota(identity.begin(), identity.end(), std::size_t{0});
  CHECK(sorted == identity);
  CHECK(a != identity);

  // Successive shuffles from one generator differ; the same seed replays them.
  std::mt19937_64 r1(7), r2(7);
  std::vector<std::size_t> x = identity, y = identity;
  shuffle(x, r1);
  shuffle(y, r2);
  CHECK(x == y);
  std::vector<std::size_t> x2 = identity;
  shuffle(x2, r1);
  CHECK(x2 != x);

  // uniform_below stays in range and hits every value.
  std::mt19937_64 r3(1);
  std::vector<int> seen(7, 0);
  for (int i = 0; i < 700; ++i) {
    const auto v = uniform_below(r3, 7);
    REQUIRE(v < 7);
    ++seen[static_cast<std::size_t>(v)];
  }
  for (const int s : seen) CHECK(s > 0);
}

TEST_CASE("seeded split holds every index once with 10 percent for validation") {
  const IndexSplit s = split_indices(105, 0.1, 5);
  CHECK(s.validation.size() == 11);  // round(10.5)
  CHECK(s.train.size() == 94);
  std::vector<std::size_t> all = s.train;
  all.insert(all.end(), s.validation.begin(), s.validation.end());
  std::sort(all.begin(), all.end());
  std::vector<std::size_t> identity(105);
  std::iota(identity.begin(), identity.end(), std::size_t{0});
  CHECK(all == identity);
  CHECK(std::is_sorted(s.validation.begin(), s.validation.end()));
  const IndexSplit again = split_indices(105, 0.1, 5);
  CHECK(again.validation == s.validation);
  CHECK(split_indices(105, 0.1, 6).validation != s.validation);
  CHECK(split_indices(30, 0.1, 1).validation.size() == 3);
  CHECK(split_indices(0, 0.1, 1).train.empty());
  CHECK_THROWS_AS(split_indices(10, 1.5, 1), Error);
}

}  // TEST_SUITE
