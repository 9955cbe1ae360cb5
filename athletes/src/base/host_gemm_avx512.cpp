// host_gemm's AVX-512 kernel (host_gemm_avx512.hpp). Q's block of K_BLOCK rows is packed into
// panels 32 (or, for the last, 16) columns wide, zero-padded; each tile of C — 12 rows × 32
// columns in 24 registers, or 16 × 16 — sums P's broadcast elements times the panel's rows over
// the block, then is stored (or added to C) once, the ragged columns through a mask. P is read
// where it lies: its rows, or with transpose_p its columns, are the streams the tile broadcasts
// from. No packing of P, no separate pass clearing C: on these thin products those were what
// OpenBLAS spent beside its kernel.
#include "host_gemm_avx512.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#define ATHLETES_AVX512 __attribute__((target("avx512f")))

namespace athletes::detail {
namespace {

constexpr std::int64_t kBlock = 256;  // rows of Q per packed block (measured: 64–256 alike)

// C's tile [MR, 16·NV] (+)= P's rows [MR, kc] · the panel [kc, 16·NV]. `last` masks the columns of
// the tile's last vector that C has.
template <bool transpose_p, int MR, int NV>
ATHLETES_AVX512 inline void tile(std::int64_t kc, const float* P, std::int64_t lp, const float* panel, bool add,
                                 float* C, std::int64_t ldc, __mmask16 last) {
  __m512 sum[MR][NV];
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) sum[r][v] = _mm512_setzero_ps();
  for (std::int64_t p = 0; p < kc; ++p) {
    __m512 q[NV];
    for (int v = 0; v < NV; ++v) q[v] = _mm512_loadu_ps(panel + (p * NV + v) * 16);
    for (int r = 0; r < MR; ++r) {
      const __m512 a = _mm512_set1_ps(transpose_p ? P[p * lp + r] : P[r * lp + p]);
      for (int v = 0; v < NV; ++v) sum[r][v] = _mm512_fmadd_ps(a, q[v], sum[r][v]);
    }
  }
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) {
      float* c = C + r * ldc + v * 16;
      const __mmask16 mask = v == NV - 1 ? last : __mmask16(0xFFFF);
      __m512 x = sum[r][v];
      if (add) x = _mm512_add_ps(x, _mm512_maskz_loadu_ps(mask, c));
      _mm512_mask_storeu_ps(c, mask, x);
    }
}

// All M rows of C against one panel: full tiles, then the rest 8 rows or fewer at a time.
template <bool transpose_p, int NV>
ATHLETES_AVX512 void panel_rows(std::int64_t M, std::int64_t kc, const float* P, std::int64_t lp,
                                const float* panel, bool add, float* C, std::int64_t ldc, __mmask16 last) {
  constexpr int MR = NV == 2 ? 12 : 16;
  const std::int64_t row_step = transpose_p ? 1 : lp;  // from row i of P to row i + 1
  std::int64_t i = 0;
  for (; i + MR <= M; i += MR) tile<transpose_p, MR, NV>(kc, P + i * row_step, lp, panel, add, C + i * ldc, ldc, last);
  for (; i < M;) {
    const std::int64_t rows = std::min<std::int64_t>(8, M - i);
    const float* p = P + i * row_step;
    float* c = C + i * ldc;
    switch (rows) {
      case 1: tile<transpose_p, 1, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 2: tile<transpose_p, 2, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 3: tile<transpose_p, 3, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 4: tile<transpose_p, 4, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 5: tile<transpose_p, 5, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 6: tile<transpose_p, 6, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      case 7: tile<transpose_p, 7, NV>(kc, p, lp, panel, add, c, ldc, last); break;
      default: tile<transpose_p, 8, NV>(kc, p, lp, panel, add, c, ldc, last); break;
    }
    i += rows;
  }
}

}  // namespace

ATHLETES_AVX512 void row_major_gemm_avx512(bool transpose_p, bool transpose_q, std::int64_t M, std::int64_t N, std::int64_t K,
                                           const float* P, std::int64_t lp, const float* Q, std::int64_t lq, bool accumulate, float* C,
                                           std::int64_t ldc) {
  thread_local std::vector<float> panel;
  for (std::int64_t k0 = 0; k0 < K; k0 += kBlock) {
    const std::int64_t kc = std::min(kBlock, K - k0);
    const bool add = accumulate || k0 > 0;
    const float* P_block = transpose_p ? P + k0 * lp : P + k0;
    for (std::int64_t j0 = 0; j0 < N; j0 += 32) {
      const std::int64_t columns = std::min<std::int64_t>(32, N - j0);
      const int vectors = columns > 16 ? 2 : 1, width = 16 * vectors;
      panel.assign(static_cast<std::size_t>(kc * width), 0.0f);
      for (std::int64_t p = 0; p < kc; ++p)
        for (std::int64_t j = 0; j < columns; ++j)
          panel[p * width + j] = transpose_q ? Q[(j0 + j) * lq + k0 + p] : Q[(k0 + p) * lq + j0 + j];
      const auto last = static_cast<__mmask16>((1u << (columns - 16 * (vectors - 1))) - 1u);
      const float* q = panel.data();
      float* c = C + j0;
      if (transpose_p) {
        if (vectors == 2) panel_rows<true, 2>(M, kc, P_block, lp, q, add, c, ldc, last);
        else panel_rows<true, 1>(M, kc, P_block, lp, q, add, c, ldc, last);
      } else {
        if (vectors == 2) panel_rows<false, 2>(M, kc, P_block, lp, q, add, c, ldc, last);
        else panel_rows<false, 1>(M, kc, P_block, lp, q, add, c, ldc, last);
      }
    }
  }
}

}  // namespace athletes::detail

#else

namespace athletes::detail {
void row_major_gemm_avx512(bool, bool, std::int64_t, std::int64_t, std::int64_t, const float*, std::int64_t, const float*,
                           std::int64_t, bool, float*, std::int64_t) {
  throw std::logic_error("host_gemm: the AVX-512 kernel exists on x86-64 only");
}
}  // namespace athletes::detail

#endif
