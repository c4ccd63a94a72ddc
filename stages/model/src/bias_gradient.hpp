#pragma once
// Internal: dL/d bias of a conv or linear layer, shared by both.

#include <cstddef>
#include <vector>

namespace myoflow::model::detail {

/// bias_grad[o] += sum over r of dy[r][o] (dy: rows x n, row-major), each sum in double over
/// r = 0 .. rows-1 in order. Accumulated row by row, so the inner loop runs along a row and
/// vectorises; `sum` is the caller's scratch of n values (no allocation once it has them).
inline void add_bias_gradient(const float* dy, std::size_t rows, std::size_t n, std::vector<double>& sum,
                              float* bias_grad) {
  sum.assign(n, 0.0);
  for (std::size_t r = 0; r < rows; ++r) {
    const float* dyr = dy + r * n;
    for (std::size_t o = 0; o < n; ++o) sum[o] += static_cast<double>(dyr[o]);
  }
  for (std::size_t o = 0; o < n; ++o) bias_grad[o] += static_cast<float>(sum[o]);
}

}  // namespace myoflow::model::detail
