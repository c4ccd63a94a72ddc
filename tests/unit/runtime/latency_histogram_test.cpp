#include "myoflow/runtime/latency_histogram.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <vector>

using myoflow::runtime::LatencyHistogram;

TEST_SUITE("runtime.latency_histogram") {

TEST_CASE("quantiles are within 1/64 of the exact order statistic over 1 µs to 10 ms") {
  std::mt19937_64 rng(3);
  std::lognormal_distribution<double> d(std::log(50'000.0), 1.2);
  std::vector<std::int64_t> v;
  LatencyHistogram h;
  for (int i = 0; i < 20000; ++i) {
    const auto x = static_cast<std::int64_t>(std::clamp(d(rng), 1e3, 1e7));
    v.push_back(x);
    h.record(x);
  }
  std::sort(v.begin(), v.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    const auto exact = static_cast<double>(v[rank - 1]);
    CHECK(std::abs(static_cast<double>(h.quantile(q)) - exact) <= exact / 64 + 1);
  }
  CHECK(h.count() == 20000);
  CHECK(h.min() == v.front());
  CHECK(h.max() == v.back());
}

TEST_CASE("small values are exact, negatives count as zero, an empty histogram answers 0") {
  LatencyHistogram h;
  CHECK(h.quantile(0.5) == 0);
  h.record(-5);
  h.record(7);
  h.record(7);
  CHECK(h.min() == 0);
  CHECK(h.quantile(0.5) == 7);
  CHECK(h.quantile(1.0) == 7);
  h.reset();
  CHECK(h.count() == 0);
}

}  // TEST_SUITE
