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
// The kernel is chosen once per process (`gemm()`): AVX2+FMA when the CPU has it (a separate
// translation unit built with -mavx2 -mfma that includes no Eigen or standard-library
// templates, so no code compiled for AVX2 can be merged into other code), else a portable loop.

#include <cstddef>

namespace myoflow::model::detail {

using GemmFn = void (*)(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda,
                        const float* b, std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;

void gemm_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;
void gemm_avx2(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
               std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept;

/// The kernel for this CPU, resolved on first call.
GemmFn gemm() noexcept;
/// "avx2-fma" or "portable".
const char* gemm_name() noexcept;

}  // namespace myoflow::model::detail
