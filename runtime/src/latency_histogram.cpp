#include "myoflow/runtime/latency_histogram.hpp"

#include "myoflow/runtime/quantile.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace myoflow::runtime {
namespace {

constexpr int sub = LatencyHistogram::sub_bits;
constexpr std::uint64_t sub_count = std::uint64_t{1} << sub;

int bucket_of(std::uint64_t v) noexcept {
  if (v < sub_count) return static_cast<int>(v);
  const int e = static_cast<int>(std::bit_width(v)) - 1;  // floor(log2 v) >= sub
  const auto s = static_cast<int>((v >> (e - sub)) & (sub_count - 1));
  return static_cast<int>(sub_count) + (e - sub) * static_cast<int>(sub_count) + s;
}

// [lower, upper) of a bucket.
void bounds_of(int b, double& lo, double& hi) noexcept {
  if (b < static_cast<int>(sub_count)) {
    lo = b;
    hi = b + 1;
    return;
  }
  const int e = (b - static_cast<int>(sub_count)) / static_cast<int>(sub_count) + sub;
  const int s = (b - static_cast<int>(sub_count)) % static_cast<int>(sub_count);
  const double width = std::ldexp(1.0, e - sub);
  lo = std::ldexp(1.0, e) + s * width;
  hi = lo + width;
}

}  // namespace

void LatencyHistogram::record(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  ++buckets_[static_cast<std::size_t>(bucket_of(static_cast<std::uint64_t>(ns)))];
  if (count_ == 0 || ns < min_) min_ = ns;
  if (count_ == 0 || ns > max_) max_ = ns;
  ++count_;
  sum_ += ns;
}

void LatencyHistogram::reset() noexcept { *this = LatencyHistogram{}; }

std::int64_t LatencyHistogram::quantile(double q) const noexcept {
  if (count_ == 0) return 0;
  const std::uint64_t rank = nearest_rank_index(count_, q);  // the rank rule of every quantile (quantile.hpp)
  std::uint64_t seen = 0;
  for (int b = 0; b < bucket_count; ++b) {
    seen += buckets_[static_cast<std::size_t>(b)];
    if (seen >= rank) {
      double lo = 0, hi = 0;
      bounds_of(b, lo, hi);
      const auto mid = static_cast<std::int64_t>(lo + (hi - lo) / 2);
      return std::clamp(mid, min_, max_);
    }
  }
  return max_;
}

}  // namespace myoflow::runtime
