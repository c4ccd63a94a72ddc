#pragma once
// Internal: im2col's copy (conv2d.cpp). For one example, output row and kernel row, the
// im2col rows of consecutive output columns take runs of the input that start `cin` floats
// apart; one call copies all of them.
//
//   dst[r * dst_stride + j] = src[r * src_stride + j]   for r < count, j < len
//
// The AVX-512F version (runs_avx512.cpp, built with -mavx512f like gemm_avx512.cpp, intrinsics
// only) moves 16 floats at a time with a masked tail; the portable loop is what the rest of the
// project is built for (SSE2). Both copy, so both give the same bits.

#include <cstddef>

namespace myoflow::model::detail {

void copy_runs(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride, std::size_t count,
               std::size_t len) noexcept;
void copy_runs_portable(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride,
                        std::size_t count, std::size_t len) noexcept;
void copy_runs_avx512(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride,
                      std::size_t count, std::size_t len) noexcept;

}  // namespace myoflow::model::detail
