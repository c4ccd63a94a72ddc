#pragma once
// A fixed-size latency histogram (no allocation, O(1) record): exact below 64 ns, then 64
// sub-buckets per power of two, so a quantile is off by at most 1/64 (1.6 %) of its value.
// Min, max, count and mean are exact.

#include <array>
#include <cstdint>

namespace myoflow::runtime {

class LatencyHistogram {
 public:
  void record(std::int64_t ns) noexcept;  // negative values count as 0
  void reset() noexcept;

  std::uint64_t count() const noexcept { return count_; }
  std::int64_t min() const noexcept { return count_ ? min_ : 0; }
  std::int64_t max() const noexcept { return count_ ? max_ : 0; }
  double mean() const noexcept { return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0; }
  /// The q-quantile (0 <= q <= 1): the middle of the bucket holding it, clamped to [min, max]; 0 if empty.
  std::int64_t quantile(double q) const noexcept;

  static constexpr int sub_bits = 6;
  static constexpr int bucket_count = (64 - sub_bits) * (1 << sub_bits) + (1 << sub_bits);

 private:
  std::array<std::uint64_t, bucket_count> buckets_{};
  std::uint64_t count_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
  std::int64_t sum_ = 0;
};

}  // namespace myoflow::runtime
