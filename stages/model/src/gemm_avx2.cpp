// AVX2 + FMA micro-kernel for detail::gemm (see gemm.hpp for the contract). Built with
// -mavx2 -mfma (stages/model/CMakeLists.txt) and called only when the CPU has both.
// Includes nothing but intrinsics, so no inline template compiled here can replace the
// portable copy used elsewhere.
//
// Tiling: MR = 6 rows of A by 16 columns of B (two 8-lane vectors) -> 12 accumulators, one per
// (row, lane); per k: 2 loads of B, 6 broadcasts of A, 12 FMAs. Fewer rows (row tails, and the
// batch-1 case: a GEMV) take wider tiles, up to 64 columns for one row, so that enough
// independent FMA chains hide the FMA latency; k is never split, which keeps every element's
// summation order (gemm.hpp). gemm_at_acc_avx2 reads A transposed and goes on with the chains
// from the values in C. Column tails use masked loads and stores (lanes past n are
// neither read nor written).

#include <immintrin.h>

#include <cstddef>

#include "gemm.hpp"

namespace myoflow::model::detail {
namespace {

alignas(32) constexpr int k_mask_table[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};

/// First r lanes set, 1 <= r <= 8.
inline __m256i lanes(std::size_t r) noexcept {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(k_mask_table + 8 - r));
}

// One MR x (8*NV) tile of C. MASK: the last vector holds fewer than 8 valid columns. ACC: the
// chains go on from the values in C (gemm_avx2_acc) instead of starting at 0.
template <int MR, int NV, bool MASK, bool ACC, bool AT>
inline void tile(std::size_t kdim, const float* a, std::size_t lda, const float* b, std::size_t ldb,
                 const float* bias, float* c, std::size_t ldc, __m256i mask) noexcept {
  __m256 acc[MR][NV];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) {
      const float* cr = c + static_cast<std::size_t>(r) * ldc + 8 * v;
      if constexpr (ACC)
        acc[r][v] = (MASK && v == NV - 1) ? _mm256_maskload_ps(cr, mask) : _mm256_loadu_ps(cr);
      else
        acc[r][v] = _mm256_setzero_ps();
    }

  for (std::size_t p = 0; p < kdim; ++p) {
    const float* bp = b + p * ldb;
    __m256 bv[NV];
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v)
      bv[v] = (MASK && v == NV - 1) ? _mm256_maskload_ps(bp + 8 * v, mask) : _mm256_loadu_ps(bp + 8 * v);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m256 av = _mm256_broadcast_ss(AT ? a + p * lda + static_cast<std::size_t>(r) : a + static_cast<std::size_t>(r) * lda + p);
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm256_fmadd_ps(av, bv[v], acc[r][v]);
    }
  }

  __m256 bias_v[NV];
#pragma GCC unroll 8
  for (int v = 0; v < NV; ++v) {
    if (bias == nullptr)
      bias_v[v] = _mm256_setzero_ps();
    else
      bias_v[v] = (MASK && v == NV - 1) ? _mm256_maskload_ps(bias + 8 * v, mask) : _mm256_loadu_ps(bias + 8 * v);
  }
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    float* cr = c + static_cast<std::size_t>(r) * ldc;
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) {
      const __m256 out = bias == nullptr ? acc[r][v] : _mm256_add_ps(acc[r][v], bias_v[v]);
      if (MASK && v == NV - 1)
        _mm256_maskstore_ps(cr + 8 * v, mask, out);
      else
        _mm256_storeu_ps(cr + 8 * v, out);
    }
  }
}

// Vectors per tile for MR rows: about 8 to 12 accumulators.
template <int MR>
constexpr int wide_vectors = MR >= 5 ? 2 : MR >= 3 ? 3 : MR == 2 ? 4 : 8;

template <int MR, bool ACC, bool AT>
void row_block(std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b, std::size_t ldb,
               const float* bias, float* c, std::size_t ldc) noexcept {
  const __m256i none = _mm256_setzero_si256();
  constexpr int nvw = wide_vectors<MR>;
  constexpr std::size_t wcols = 8 * static_cast<std::size_t>(nvw);
  std::size_t j = 0;
  if constexpr (nvw > 2)
    for (; j + wcols <= n; j += wcols)
      tile<MR, nvw, false, ACC, AT>(k, a, lda, b + j, ldb, bias == nullptr ? nullptr : bias + j, c + j, ldc, none);
  for (; j + 16 <= n; j += 16)
    tile<MR, 2, false, ACC, AT>(k, a, lda, b + j, ldb, bias == nullptr ? nullptr : bias + j, c + j, ldc, none);
  const std::size_t rest = n - j;
  const float* bj = bias == nullptr ? nullptr : bias + j;
  if (rest > 8)
    tile<MR, 2, true, ACC, AT>(k, a, lda, b + j, ldb, bj, c + j, ldc, lanes(rest - 8));
  else if (rest == 8)
    tile<MR, 1, false, ACC, AT>(k, a, lda, b + j, ldb, bj, c + j, ldc, none);
  else if (rest > 0)
    tile<MR, 1, true, ACC, AT>(k, a, lda, b + j, ldb, bj, c + j, ldc, lanes(rest));
}

template <bool ACC, bool AT = false>
void rows(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
          std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  std::size_t i = 0;
  // Row i of A starts at a + i * lda, or at a + i when A is given transposed ([k][m]).
  for (; i + 6 <= m; i += 6) row_block<6, ACC, AT>(n, k, AT ? a + i : a + i * lda, lda, b, ldb, bias, c + i * ldc, ldc);
  const float* ai = AT ? a + i : a + i * lda;
  float* ci = c + i * ldc;
  switch (m - i) {
    case 5: row_block<5, ACC, AT>(n, k, ai, lda, b, ldb, bias, ci, ldc); break;
    case 4: row_block<4, ACC, AT>(n, k, ai, lda, b, ldb, bias, ci, ldc); break;
    case 3: row_block<3, ACC, AT>(n, k, ai, lda, b, ldb, bias, ci, ldc); break;
    case 2: row_block<2, ACC, AT>(n, k, ai, lda, b, ldb, bias, ci, ldc); break;
    case 1: row_block<1, ACC, AT>(n, k, ai, lda, b, ldb, bias, ci, ldc); break;
    default: break;
  }
}

}  // namespace

void gemm_avx2(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
               std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  rows<false>(m, n, k, a, lda, b, ldb, bias, c, ldc);
}

void gemm_at_acc_avx2(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                      std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  rows<true, true>(m, n, k, a, lda, b, ldb, bias, c, ldc);
}

}  // namespace myoflow::model::detail
