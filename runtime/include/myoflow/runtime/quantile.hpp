#pragma once
// The one quantile of every published figure (sink reports, relabel's decision delays, the
// transport and inference benchmarks, LatencyHistogram's bucket choice): the nearest rank. The
// q-quantile of n values is the ceil(q n)-th smallest (1-based), so p99 of 100 values is the
// 99th and p99.9 of fewer than 1000 is the largest; q <= 0 gives the smallest, none gives 0.
// A value that was measured, never an interpolation between two. docs/benchmarks.md says so.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace myoflow::runtime {

/// 1-based rank of the q-quantile among n values (n > 0).
inline std::size_t nearest_rank_index(std::size_t n, double q) noexcept {
  if (!(q > 0)) return 1;
  // ceil(q n) in exact arithmetic; q n is computed with a rounding error far below 1e-9.
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(n) - 1e-9));
  return std::clamp<std::size_t>(rank, 1, n);
}

/// The nearest-rank q-quantile of values sorted ascending.
template <class T>
T nearest_rank(std::span<const T> sorted, double q) noexcept {
  if (sorted.empty()) return T{};
  return sorted[nearest_rank_index(sorted.size(), q) - 1];
}
template <class T>
T nearest_rank(const std::vector<T>& sorted, double q) noexcept {
  return nearest_rank(std::span<const T>(sorted), q);
}

/// The same of values in any order; reorders them (nth_element), O(n).
template <class T>
T nearest_rank_unsorted(std::vector<T>& v, double q) noexcept {
  if (v.empty()) return T{};
  const auto k = static_cast<std::ptrdiff_t>(nearest_rank_index(v.size(), q) - 1);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

}  // namespace myoflow::runtime
