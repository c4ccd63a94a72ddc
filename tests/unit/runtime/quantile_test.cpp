// The one quantile (runtime/quantile.hpp): the nearest rank ceil(q n), sorted or not, and the
// histogram reading the same rank.

#include "myoflow/runtime/quantile.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include "myoflow/runtime/latency_histogram.hpp"

using namespace myoflow::runtime;

TEST_SUITE("runtime.quantile") {

TEST_CASE("nearest rank: p50 of two is the first, p99 of 100 the 99th, p99.9 of fewer than 1000 the max") {
  CHECK(nearest_rank(std::vector<int>{}, 0.5) == 0);
  CHECK(nearest_rank(std::vector<int>{7, 9}, 0.5) == 7);
  CHECK(nearest_rank(std::vector<int>{7, 9}, 0.51) == 9);
  std::vector<int> hundred(100);
  std::iota(hundred.begin(), hundred.end(), 1);
  CHECK(nearest_rank(hundred, 0.99) == 99);
  CHECK(nearest_rank(hundred, 0.999) == 100);
  CHECK(nearest_rank(hundred, 0.0) == 1);
  CHECK(nearest_rank(hundred, 1.0) == 100);
  CHECK(nearest_rank(hundred, 0.1) == 10);  // exactly 10 % at or below: q n = 10 is not rounded up to 11
}

TEST_CASE("nearest_rank_unsorted equals nearest_rank of the sorted values at every q") {
  std::mt19937 rng(3);
  std::vector<long> v(257);
  for (auto& x : v) x = static_cast<long>(rng() % 1000);
  std::vector<long> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (double q : {0.0, 0.01, 0.25, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    std::vector<long> w = v;
    CAPTURE(q);
    CHECK(nearest_rank_unsorted(w, q) == nearest_rank(sorted, q));
  }
}

TEST_CASE("the latency histogram reads the same rank, within its bucket width") {
  LatencyHistogram h;
  std::vector<long> v;
  for (long i = 1; i <= 1000; ++i) {
    v.push_back(i * 1000);
    h.record(i * 1000);
  }
  for (double q : {0.5, 0.9, 0.99}) {
    const double exact = static_cast<double>(nearest_rank(v, q));
    CHECK(static_cast<double>(h.quantile(q)) == doctest::Approx(exact).epsilon(1.0 / 64));
  }
}

}  // TEST_SUITE
