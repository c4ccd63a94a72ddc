#include "gemm.hpp"

#include <cstdlib>
#include <cstring>

#include "parallel.hpp"

namespace myoflow::model::detail {

namespace {
void portable(bool acc, bool at, std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda,
              const float* b, std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  for (std::size_t i = 0; i < m; ++i) {
    float* ci = c + i * ldc;  // [n]
    if (!acc)
      for (std::size_t j = 0; j < n; ++j) ci[j] = 0.0f;
    for (std::size_t p = 0; p < k; ++p) {  // k in order for every element: the determinism contract
      const float av = at ? a[p * lda + i] : a[i * lda + p];
      const float* bp = b + p * ldb;
      for (std::size_t j = 0; j < n; ++j) ci[j] += av * bp[j];
    }
    if (bias != nullptr)
      for (std::size_t j = 0; j < n; ++j) ci[j] += bias[j];
  }
}
}  // namespace

void gemm_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  portable(false, false, m, n, k, a, lda, b, ldb, bias, c, ldc);
}

void gemm_at_acc_portable(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                          std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  portable(true, true, m, n, k, a, lda, b, ldb, bias, c, ldc);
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
bool cpu_has_avx512f() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}
// MYOFLOW_GEMM=avx2|portable picks a narrower kernel than the CPU allows (benchmarks, checks).
bool allowed(const char* kernel) noexcept {
  const char* want = std::getenv("MYOFLOW_GEMM");
  if (want == nullptr || *want == '\0') return true;
  if (std::strcmp(want, "portable") == 0) return false;
  return std::strcmp(want, "avx2") == 0 ? std::strcmp(kernel, "avx2") == 0 : true;
}
const bool k_avx512 = cpu_has_avx512f() && allowed("avx512");
const bool k_avx2 = cpu_has_avx2_fma() && allowed("avx2");
}  // namespace

GemmFn kernel() noexcept { return k_avx512 ? &gemm_avx512 : k_avx2 ? &gemm_avx2 : &gemm_portable; }
GemmFn kernel_at_acc() noexcept {
  return k_avx512 ? &gemm_at_acc_avx512 : k_avx2 ? &gemm_at_acc_avx2 : &gemm_at_acc_portable;
}

// Large products (training batches, not batch-1 inference) are split over the helper thread
// (parallel.hpp): by rows, the caller taking the top whole 6-row tiles, or by columns when there
// are too few rows to share (a conv layer's weight gradient: its rows are the output channels).
// Every element is still one kernel call's FMA chain, so the result does not depend on the split
// or the thread count.
//
// 8 M multiply-adds (about 40 us here). The TSD DNN's batch-64 products (~5 M) stay whole:
// split at 2^22, its step was 5 % slower. Its first layer at batch 128 (~10 M) is split and no
// slower for it; the ConvNet's batch-64 products (8-16 M, SCADANN's step 3) gain from the split.
constexpr double k_split_macs = 1 << 23;

void gemm_dispatch(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                   std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  const bool large = static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k) >= k_split_macs;
  if (m >= 24) {
    split_if(large, m, (m / 2 + 5) / 6 * 6, [&](std::size_t r0, std::size_t r1) noexcept {
      kernel()(r1 - r0, n, k, a + r0 * lda, lda, b, ldb, bias, c + r0 * ldc, ldc);
    });
  } else if (n >= 64) {
    split_if(large, n, (n / 2 + 31) / 32 * 32, [&](std::size_t j0, std::size_t j1) noexcept {
      kernel()(m, j1 - j0, k, a, lda, b + j0, ldb, bias == nullptr ? nullptr : bias + j0, c + j0, ldc);
    });
  } else {
    kernel()(m, n, k, a, lda, b, ldb, bias, c, ldc);
  }
}

GemmFn gemm() noexcept { return &gemm_dispatch; }
const char* gemm_name() noexcept { return k_avx512 ? "avx512f" : k_avx2 ? "avx2-fma" : "portable"; }

}  // namespace myoflow::model::detail
