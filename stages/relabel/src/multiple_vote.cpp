// MV (SCADANN reference §9) and the primitives shared with the stability heuristic.

#include "myoflow/relabel/multiple_vote.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "myoflow/runtime/error.hpp"

namespace myoflow::relabel {
namespace {

template <class T>
void check_softmax_impl(const T* probs, std::size_t n, std::size_t classes, const char* what) {
  if (classes == 0) throw Error(Exit::data, "{}: 0 classes; softmax rows need at least one", what);
  if (n == 0) return;
  if (probs == nullptr) throw Error(Exit::data, "{}: {} rows but no data", what, n);
  for (std::size_t i = 0; i < n; ++i) {
    const T* row = probs + i * classes;
    double sum = 0.0;
    for (std::size_t k = 0; k < classes; ++k) {
      const auto v = static_cast<double>(row[k]);
      if (!std::isfinite(v))
        throw Error(Exit::data, "{}: row {} class {} is {}; softmax values must be finite", what, i, k, v);
      if (v < 0.0)
        throw Error(Exit::data, "{}: row {} class {} is {}; softmax values cannot be negative (logits?)", what, i, k, v);
      sum += v;
    }
    if (!(sum > 0.0)) throw Error(Exit::data, "{}: row {} is all zeros; a softmax row sums to 1", what, i);
  }
}

template <class T>
void column_medians_impl(const T* rows, std::size_t count, std::size_t classes, double* scratch, double* out) noexcept {
  const std::size_t mid = count / 2;
  for (std::size_t k = 0; k < classes; ++k) {
    for (std::size_t r = 0; r < count; ++r) scratch[r] = static_cast<double>(rows[r * classes + k]);
    std::nth_element(scratch, scratch + mid, scratch + count);
    double m = scratch[mid];
    if (count % 2 == 0) {
      // NumPy: the mean of the two middle values; the lower one is the largest of the lower half.
      const double lower = *std::max_element(scratch, scratch + mid);
      m = (lower + m) / 2.0;
    }
    out[k] = m;
  }
}

template <class T>
void mv_one(const T* probs, std::size_t n, std::size_t classes, std::size_t h, double* scratch, double* med,
            std::int32_t* out) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= h ? i - h : 0;
    const std::size_t hi = std::min(n, i + h);  // > i since h > 0
    column_medians_impl(probs + lo * classes, hi - lo, classes, scratch, med);
    out[i] = static_cast<std::int32_t>(argmax(med, classes));
  }
}

template <class T>
std::vector<std::int32_t> mv_impl(const T* probs, std::size_t n, std::size_t classes,
                                  std::span<const std::size_t> offsets, std::size_t h) {
  if (h == 0) throw Error(Exit::usage, "MV half-window is 0 segments; it must be at least 1 (20 = 1 s at 50 ms)");
  check_softmax_impl(probs, n, classes, "probs");
  check_offsets(offsets, n);
  std::vector<std::int32_t> out(n, -1);
  if (n == 0) return out;
  std::vector<double> scratch(std::min(n, 2 * h)), med(classes);
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    const std::size_t a = offsets[s], b = offsets[s + 1];
    mv_one(probs + a * classes, b - a, classes, h, scratch.data(), med.data(), out.data() + a);
  }
  return out;
}

}  // namespace

void check_softmax(const float* probs, std::size_t n, std::size_t classes, const char* what) {
  check_softmax_impl(probs, n, classes, what);
}
void check_softmax(const double* probs, std::size_t n, std::size_t classes, const char* what) {
  check_softmax_impl(probs, n, classes, what);
}

void check_offsets(std::span<const std::size_t> offsets, std::size_t n) {
  if (offsets.size() < 2)
    throw Error(Exit::data, "sequence offsets hold {} entries; they need at least 2 (0 and the row count {})",
                offsets.size(), n);
  if (offsets.front() != 0) throw Error(Exit::data, "sequence offsets start at {}, not 0", offsets.front());
  if (offsets.back() != n)
    throw Error(Exit::data, "sequence offsets end at {}, but there are {} rows", offsets.back(), n);
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    if (offsets[s + 1] < offsets[s])
      throw Error(Exit::data, "sequence offsets decrease at entry {}: {} then {}", s + 1, offsets[s], offsets[s + 1]);
}

void column_medians(const float* rows, std::size_t count, std::size_t classes, double* scratch, double* out) noexcept {
  column_medians_impl(rows, count, classes, scratch, out);
}
void column_medians(const double* rows, std::size_t count, std::size_t classes, double* scratch, double* out) noexcept {
  column_medians_impl(rows, count, classes, scratch, out);
}

std::size_t argmax(const double* v, std::size_t count) noexcept {
  std::size_t best = 0;
  for (std::size_t k = 1; k < count; ++k)
    if (v[k] > v[best]) best = k;
  return best;
}

std::vector<std::int32_t> multiple_vote_labels(const float* probs, std::size_t n, std::size_t classes,
                                               std::size_t half_window) {
  const std::array<std::size_t, 2> whole{0, n};
  return mv_impl(probs, n, classes, whole, half_window);
}
std::vector<std::int32_t> multiple_vote_labels(const double* probs, std::size_t n, std::size_t classes,
                                               std::size_t half_window) {
  const std::array<std::size_t, 2> whole{0, n};
  return mv_impl(probs, n, classes, whole, half_window);
}
std::vector<std::int32_t> multiple_vote_labels(const float* probs, std::size_t n, std::size_t classes,
                                               std::span<const std::size_t> offsets, std::size_t half_window) {
  return mv_impl(probs, n, classes, offsets, half_window);
}
std::vector<std::int32_t> multiple_vote_labels(const double* probs, std::size_t n, std::size_t classes,
                                               std::span<const std::size_t> offsets, std::size_t half_window) {
  return mv_impl(probs, n, classes, offsets, half_window);
}

}  // namespace myoflow::relabel
