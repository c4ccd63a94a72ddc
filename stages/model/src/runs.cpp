#include "runs.hpp"

#include <cstring>

#include "gemm.hpp"

namespace myoflow::model::detail {

void copy_runs_portable(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride,
                        std::size_t count, std::size_t len) noexcept {
  for (std::size_t r = 0; r < count; ++r) {
    const float* s = src + r * src_stride;
    float* d = dst + r * dst_stride;
    for (std::size_t j = 0; j < len; ++j) d[j] = s[j];
  }
}

void copy_runs(float* dst, std::size_t dst_stride, const float* src, std::size_t src_stride, std::size_t count,
               std::size_t len) noexcept {
  // The GEMM's choice of CPU path (gemm.hpp: AVX-512F when the CPU has it, MYOFLOW_GEMM narrows it).
  static const bool avx512 = std::strcmp(gemm_name(), "avx512f") == 0;
  (avx512 ? copy_runs_avx512 : copy_runs_portable)(dst, dst_stride, src, src_stride, count, len);
}

}  // namespace myoflow::model::detail
