// AVX-512F copy of im2col's runs (runs.hpp). Built with -mavx512f (stages/model/CMakeLists.txt)
// and called only when the CPU has it. Includes nothing but intrinsics, so no inline template
// compiled here can replace a copy used elsewhere.

#include <immintrin.h>

#include <cstddef>

#include "runs.hpp"

namespace myoflow::model::detail {

void copy_runs_avx512(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride,
                      std::size_t count, std::size_t len) noexcept {
  const std::size_t full = len / 16 * 16;
  const auto tail = static_cast<__mmask16>((1u << (len - full)) - 1u);
  for (std::size_t r = 0; r < count; ++r) {
    const float* s = src + r * src_stride;
    float* d = dst + r * dst_stride;
    std::size_t j = 0;
    for (; j < full; j += 16) _mm512_storeu_ps(d + j, _mm512_loadu_ps(s + j));
    if (tail != 0) _mm512_mask_storeu_ps(d + j, tail, _mm512_maskz_loadu_ps(tail, s + j));
  }
}

}  // namespace myoflow::model::detail
