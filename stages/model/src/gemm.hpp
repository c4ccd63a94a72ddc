#pragma once
// Internal: the one matrix product every conv and linear layer runs on.
//
//   C = A * B (+ bias), all float32 row-major:
//     A [m][k], row stride lda   (conv: im2col rows, one per output pixel; linear: examples)
//     B [k][n], row stride ldb   (the layer's packed weight, W^T)
//     C [m][n], row stride ldc   (NHWC output: channel fastest)
//     bias [n] or nullptr
//
// Determinism: every C element is one multiply-add chain over k = 0 .. k-1 in order, then
// + bias. Its value does not depend on m, n or how the kernel tiles them, so a batch gives
// bit-identical rows to single examples run one by one.
//
// The kernel is chosen once per process (`gemm()`): AVX-512F, else AVX2+FMA when the CPU has
// it (separate translation units built with -mavx512f / -mavx2 -mfma that include no Eigen or
// standard-library templates, so no code compiled for them can be merged into other code), else
// a portable loop. The two vector kernels give the same bits (one FMA chain per element).

#include <cstddef>

namespace myoflow::model::detail {

using GemmFn = void (*)(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda,
                        const float* b, std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;

void gemm_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;
void gemm_avx2(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
               std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;
void gemm_avx512(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                 std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;

/// C += A * B (+ bias) with A given transposed: [k][m], row stride lda (element (i, p) at
/// a[p * lda + i]); each element's chain goes on from the value in C instead of 0. On a zeroed C
/// this is the plain product's chain (which starts at 0 too), and running k in two calls, [0, k1)
/// then [k1, k), gives the bits of one call over [0, k) when the bias is given only to the last.
/// A conv layer's weight gradient dY^T col reads dY [rows][out] this way, without a transposed
/// copy, and sums over the batch's output pixels in example chunks (conv2d.cpp).
void gemm_at_acc_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda,
                          const float* b, std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;
void gemm_at_acc_avx2(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                      std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;
void gemm_at_acc_avx512(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                        std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;

/// The product for this CPU: large ones split by rows, or by columns when there are few rows,
/// over two threads (gemm.cpp and parallel.hpp, same bits whatever the split; MYOFLOW_THREADS=1
/// turns it off), the rest on the calling thread.
GemmFn gemm() noexcept;
/// The single-thread kernel for this CPU (MYOFLOW_GEMM=avx2|portable narrows the choice).
GemmFn kernel() noexcept;
/// Its twin that reads A transposed and accumulates (above).
GemmFn kernel_at_acc() noexcept;
/// "avx512f", "avx2-fma" or "portable".
const char* gemm_name() noexcept;

}  // namespace myoflow::model::detail
