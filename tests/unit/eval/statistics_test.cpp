// The method-comparison statistics of `myoflow evaluate` (eval/statistics.hpp), against
// SciPy 1.10 on small vectors: scipy.stats.wilcoxon(a, b, correction=False, method="approx"),
// mean rankdata(-scores) per block, and Holm's adjustment worked by hand.

#include <doctest/doctest.h>

#include <vector>

#include "myoflow/runtime/error.hpp"

#include "myoflow/eval/statistics.hpp"

using namespace myoflow::eval;

namespace {
const std::vector<double> a = {0.91, 0.88, 0.95, 0.80, 0.86, 0.90, 0.93, 0.85, 0.89, 0.92};
const std::vector<double> b = {0.87, 0.88, 0.90, 0.82, 0.80, 0.84, 0.91, 0.86, 0.83, 0.90};
}  // namespace

TEST_CASE("wilcoxon signed-rank drops zero differences and matches scipy's normal approximation") {
  CHECK(wilcoxon_p(a, b) == doctest::Approx(0.020655425340380347).epsilon(1e-12));
  CHECK(wilcoxon_p(a, a) == 1.0);
}

TEST_CASE("cohen's dz is the mean difference over its sample standard deviation") {
  CHECK(cohens_dz(a, b) == doctest::Approx(0.9187051424455958).epsilon(1e-12));
  CHECK(cohens_dz(a, a) == 0.0);
}

TEST_CASE("friedman mean ranks give rank 1 to the best of each block and average ties") {
  const std::vector<double> c(a.size(), 0.5);
  const auto r = friedman_mean_ranks({a, b, c});
  CHECK(r[0] == doctest::Approx(1.25));
  CHECK(r[1] == doctest::Approx(1.75));
  CHECK(r[2] == doctest::Approx(3.0));
}

TEST_CASE("holm multiplies the k-th smallest p by m - k + 1 and keeps the order") {
  const auto h = holm({0.01, 0.04, 0.03, 0.2});
  CHECK(h[0] == doctest::Approx(0.04));
  CHECK(h[1] == doctest::Approx(0.09));
  CHECK(h[2] == doctest::Approx(0.09));
  CHECK(h[3] == doctest::Approx(0.2));
}

TEST_CASE("statistics refuse paired vectors of different lengths instead of cutting the longer one") {
  const std::vector<double> longer = {0.9, 0.8, 0.7}, shorter = {0.8, 0.7};
  CHECK_THROWS_AS(wilcoxon_p(longer, shorter), myoflow::Error);
  CHECK_THROWS_AS(cohens_dz(longer, shorter), myoflow::Error);
  CHECK_THROWS_AS(friedman_mean_ranks({longer, shorter}), myoflow::Error);
  CHECK_NOTHROW(wilcoxon_p(longer, longer));
}
