// AVX-512F micro-kernel for detail::gemm (see gemm.hpp for the contract): gemm_avx2.cpp with
// 16-lane vectors and mask registers. Built with -mavx512f -mfma (stages/model/CMakeLists.txt)
// and called only when the CPU has AVX-512F. Every element is the same chain of FMAs as in the
// AVX2 kernel, so both give the same bits.
// Includes nothing but intrinsics, so no inline template compiled here can replace the
// portable copy used elsewhere.
//
// Tiling: MR = 6 rows of A by 32 columns of B (two 16-lane vectors) -> 12 accumulators; per k:
// 2 loads of B, 6 broadcasts of A, 12 FMAs. Fewer rows (row tails, and the
// batch-1 case: a GEMV) take wider tiles, up to 64 columns for one row, so that enough
// independent FMA chains hide the FMA latency. A long k is run in blocks (gemm_avx512 below), each
// chain going on from where the previous block left it, which keeps every element's summation
// order (gemm.hpp). Column tails use masked loads and stores (lanes past n are
// neither read nor written).

#include <immintrin.h>

#include <cstddef>

#include "gemm.hpp"

namespace myoflow::model::detail {
namespace {

/// First r lanes set, 1 <= r <= 16.
inline __mmask16 lanes(std::size_t r) noexcept { return static_cast<__mmask16>((1u << r) - 1u); }

// One MR x (16*NV) tile of C. MASK: the last vector holds fewer than 16 valid columns.
// ACC: the chains continue from the values in C (a later k block, see gemm_avx512) instead of 0.
template <int MR, int NV, bool MASK, bool ACC, bool AT>
inline void tile(std::size_t kdim, const float* a, std::size_t lda, const float* b, std::size_t ldb,
                 const float* bias, float* c, std::size_t ldc, __mmask16 mask) noexcept {
  __m512 acc[MR][NV];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) {
      const float* cr = c + static_cast<std::size_t>(r) * ldc + 16 * v;
      if constexpr (ACC)
        acc[r][v] = (MASK && v == NV - 1) ? _mm512_maskz_loadu_ps(mask, cr) : _mm512_loadu_ps(cr);
      else
        acc[r][v] = _mm512_setzero_ps();
    }

  for (std::size_t p = 0; p < kdim; ++p) {
    const float* bp = b + p * ldb;
    __m512 bv[NV];
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v)
      bv[v] = (MASK && v == NV - 1) ? _mm512_maskz_loadu_ps(mask, bp + 16 * v) : _mm512_loadu_ps(bp + 16 * v);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m512 av = _mm512_set1_ps(AT ? a[p * lda + static_cast<std::size_t>(r)] : a[static_cast<std::size_t>(r) * lda + p]);
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_fmadd_ps(av, bv[v], acc[r][v]);
    }
  }

  __m512 bias_v[NV];
#pragma GCC unroll 8
  for (int v = 0; v < NV; ++v) {
    if (bias == nullptr)
      bias_v[v] = _mm512_setzero_ps();
    else
      bias_v[v] = (MASK && v == NV - 1) ? _mm512_maskz_loadu_ps(mask, bias + 16 * v) : _mm512_loadu_ps(bias + 16 * v);
  }
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    float* cr = c + static_cast<std::size_t>(r) * ldc;
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) {
      const __m512 out = bias == nullptr ? acc[r][v] : _mm512_add_ps(acc[r][v], bias_v[v]);
      if (MASK && v == NV - 1)
        _mm512_mask_storeu_ps(cr + 16 * v, mask, out);
      else
        _mm512_storeu_ps(cr + 16 * v, out);
    }
  }
}

// Vectors per tile for MR rows: about 8 to 12 accumulators.
template <int MR>
constexpr int wide_vectors = MR >= 5 ? 2 : MR >= 3 ? 3 : MR == 2 ? 4 : 8;

template <int MR, bool ACC, bool AT>
void row_block(std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b, std::size_t ldb,
               const float* bias, float* c, std::size_t ldc) noexcept {
  const __mmask16 none = 0;
  constexpr int nvw = wide_vectors<MR>;
  constexpr std::size_t wcols = 16 * static_cast<std::size_t>(nvw);
  std::size_t j = 0;
  if constexpr (nvw > 2)
    for (; j + wcols <= n; j += wcols)
      tile<MR, nvw, false, ACC, AT>(k, a, lda, b + j, ldb, bias == nullptr ? nullptr : bias + j, c + j, ldc, none);
  for (; j + 32 <= n; j += 32)
    tile<MR, 2, false, ACC, AT>(k, a, lda, b + j, ldb, bias == nullptr ? nullptr : bias + j, c + j, ldc, none);
  const std::size_t rest = n - j;
  const float* bj = bias == nullptr ? nullptr : bias + j;
  if (rest > 16)
    tile<MR, 2, true, ACC, AT>(k, a, lda, b + j, ldb, bj, c + j, ldc, lanes(rest - 16));
  else if (rest == 16)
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

// A long k (a conv layer's weight gradient sums over every output pixel of the batch: 16,128 rows
// of im2col for the first block) is run in blocks of k, each of them for all rows of A, so that
// the block of B is read from cache by every 6-row tile instead of from memory. Each chain goes
// on from the value it left in C (a float, as in the register), and the bias is added after the
// last block: every element is the same FMA chain as unblocked, bit for bit.
namespace {
// AT: A transposed, and C accumulated (gemm_at_acc_avx512); else the plain product.
template <bool AT>
void blocked(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
             std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  constexpr std::size_t b_block_floats = 64 * 1024;  // 256 KiB of B per k block: within L2
  const std::size_t kc = n == 0 || b_block_floats / n < 64 ? 64 : b_block_floats / n;
  if (m <= 6 || k <= 2 * kc) {
    rows<AT, AT>(m, n, k, a, lda, b, ldb, bias, c, ldc);
    return;
  }
  for (std::size_t k0 = 0; k0 < k; k0 += kc) {
    const std::size_t len = k - k0 < kc ? k - k0 : kc;
    const float* bias_last = k0 + len == k ? bias : nullptr;
    const float* ak = AT ? a + k0 * lda : a + k0;  // column k0 of A, or its row k0 when transposed
    if (k0 == 0 && !AT)
      rows<false, AT>(m, n, len, ak, lda, b, ldb, bias_last, c, ldc);
    else
      rows<true, AT>(m, n, len, ak, lda, b + k0 * ldb, ldb, bias_last, c, ldc);
  }
}
}  // namespace

void gemm_avx512(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
               std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  blocked<false>(m, n, k, a, lda, b, ldb, bias, c, ldc);
}

void gemm_at_acc_avx512(std::size_t m, std::size_t n, std::size_t k, const float* a, std::size_t lda, const float* b,
                        std::size_t ldb, const float* bias, float* c, std::size_t ldc) noexcept {
  blocked<true>(m, n, k, a, lda, b, ldb, bias, c, ldc);
}

}  // namespace myoflow::model::detail
