#include "gemm.hpp"

namespace myoflow::model::detail {

void gemm_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  for (std::size_t i = 0; i < m; ++i) {
    float* ci = c + i * ldc;  // [n]
    for (std::size_t j = 0; j < n; ++j) ci[j] = 0.0f;
    const float* ai = a + i * lda;
    for (std::size_t p = 0; p < k; ++p) {  // k in order for every element: the determinism contract
      const float av = ai[p];
      const float* bp = b + p * ldb;
      for (std::size_t j = 0; j < n; ++j) ci[j] += av * bp[j];
    }
    if (bias != nullptr)
      for (std::size_t j = 0; j < n; ++j) ci[j] += bias[j];
  }
}

namespace {
bool cpu_has_avx2_fma() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}
const bool k_avx2 = cpu_has_avx2_fma();
}  // namespace

GemmFn gemm() noexcept { return k_avx2 ? &gemm_avx2 : &gemm_portable; }
const char* gemm_name() noexcept { return k_avx2 ? "avx2-fma" : "portable"; }

}  // namespace myoflow::model::detail
