// host_gemm's AVX-512 kernel (host_gemm_avx512.hpp). C is computed in panels 32 (or, for the
// last, 16) columns wide, blocks of kBlock inner elements and blocks of kRowBlock rows: each tile
// of C — 12 rows × 32 columns in 24 registers, or 16 × 16 — sums P's broadcast elements times the
// panel's rows over the block, then is stored (or added to C) once, the ragged columns through
// masks. Both operands are read where they lie — Q's rows, P's rows or (transpose_p) columns —
// except a Q stored transposed or a ragged panel, packed once per inner block (register
// transposes, masked copies). No packing of P, no separate pass clearing C: on these thin
// products those were what OpenBLAS spent beside its kernel.
#include "host_gemm_avx512.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#define ATHLETES_AVX512 __attribute__((target("avx512f")))
// GCC 12 takes the transpose's register arrays, every element written before it is read, for
// maybe-uninitialised inside the intrinsics' headers.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace athletes::detail {
namespace {

constexpr std::int64_t kBlock = 256;     // inner elements per block (measured: 64–256 alike)
constexpr std::int64_t kRowBlock = 192;  // rows of C per block: P's block (≤ 192 KB) stays in L2

// C's tile [MR, 16·NV] (+)= P's rows [MR, kc] · the panel [kc, 16·NV], whose rows are `ls` floats
// apart. `last` masks the columns of the tile's last vector that C has (the panel's others are 0).
template <bool transpose_p, int MR, int NV>
ATHLETES_AVX512 inline void tile(std::int64_t kc, const float* P, std::int64_t lp, const float* panel, std::int64_t ls, bool add,
                                 float* C, std::int64_t ldc, __mmask16 last) {
  __m512 sum[MR][NV];
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) sum[r][v] = _mm512_setzero_ps();
  for (std::int64_t p = 0; p < kc; ++p) {
    __m512 q[NV];
    for (int v = 0; v < NV; ++v) q[v] = _mm512_loadu_ps(panel + p * ls + v * 16);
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
ATHLETES_AVX512 void panel_rows(std::int64_t M, std::int64_t kc, const float* P, std::int64_t lp, const float* panel,
                                std::int64_t ls, bool add, float* C, std::int64_t ldc, __mmask16 last) {
  constexpr int MR = NV == 2 ? 12 : 16;
  const std::int64_t row_step = transpose_p ? 1 : lp;  // from row i of P to row i + 1
  std::int64_t i = 0;
  for (; i + MR <= M; i += MR) tile<transpose_p, MR, NV>(kc, P + i * row_step, lp, panel, ls, add, C + i * ldc, ldc, last);
  for (; i < M;) {
    const std::int64_t rows = std::min<std::int64_t>(8, M - i);
    const float* p = P + i * row_step;
    float* c = C + i * ldc;
    switch (rows) {
      case 1: tile<transpose_p, 1, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 2: tile<transpose_p, 2, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 3: tile<transpose_p, 3, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 4: tile<transpose_p, 4, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 5: tile<transpose_p, 5, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 6: tile<transpose_p, 6, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      case 7: tile<transpose_p, 7, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
      default: tile<transpose_p, 8, NV>(kc, p, lp, panel, ls, add, c, ldc, last); break;
    }
    i += rows;
  }
}

// r[0..15] → their transpose in place: out row c holds element c of each input row. Three stages
// of in-lane unpacks and cross-lane shuffles (48 instructions for 256 floats).
ATHLETES_AVX512 inline void transpose16(__m512 r[16]) {
  __m512 t[16], u[16];
  for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  // u[4i + e], 128-bit lane L: element 4L + e of rows 4i..4i+3.
  for (int i = 0; i < 4; ++i) {
    const __m512d a = _mm512_castps_pd(t[4 * i]), b = _mm512_castps_pd(t[4 * i + 1]);
    const __m512d c = _mm512_castps_pd(t[4 * i + 2]), d = _mm512_castps_pd(t[4 * i + 3]);
    u[4 * i] = _mm512_castpd_ps(_mm512_unpacklo_pd(a, c));
    u[4 * i + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(a, c));
    u[4 * i + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(b, d));
    u[4 * i + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(b, d));
  }
  for (int e = 0; e < 4; ++e) {
    const __m512 even_low = _mm512_shuffle_f32x4(u[e], u[4 + e], 0x88), odd_low = _mm512_shuffle_f32x4(u[e], u[4 + e], 0xDD);
    const __m512 even_high = _mm512_shuffle_f32x4(u[8 + e], u[12 + e], 0x88), odd_high = _mm512_shuffle_f32x4(u[8 + e], u[12 + e], 0xDD);
    r[e] = _mm512_shuffle_f32x4(even_low, even_high, 0x88);
    r[8 + e] = _mm512_shuffle_f32x4(even_low, even_high, 0xDD);
    r[4 + e] = _mm512_shuffle_f32x4(odd_low, odd_high, 0x88);
    r[12 + e] = _mm512_shuffle_f32x4(odd_low, odd_high, 0xDD);
  }
}

// The panel [kc, columns ≤ 32] of Q, 32 floats a row, zero beyond `columns`. A Q stored
// transposed — rows j of `q` ([columns, kc], stride lq) become the panel's columns — is packed by
// 16 × 16 register transposes (a scalar loop had cost a third of PPO's products on its 64 × 64
// weights, gathers a fifth); otherwise `q` is Q's block [kc, columns], copied by masked loads.
ATHLETES_AVX512 void pack_panel(bool transposed, const float* q, std::int64_t lq, std::int64_t kc, std::int64_t columns, float* panel) {
  for (int v = 0; v < 2; ++v) {
    const std::int64_t have = std::clamp<std::int64_t>(columns - 16 * v, 0, 16);
    if (have == 0) {
      for (std::int64_t p = 0; p < kc; ++p) _mm512_storeu_ps(panel + p * 32 + 16 * v, _mm512_setzero_ps());
    } else if (transposed) {
      const float* base = q + 16 * v * lq;
      for (std::int64_t p0 = 0; p0 < kc; p0 += 16) {
        const std::int64_t n = std::min<std::int64_t>(16, kc - p0);
        const auto along = static_cast<__mmask16>((1u << n) - 1u);
        __m512 r[16];
        for (int i = 0; i < 16; ++i) r[i] = i < have ? _mm512_maskz_loadu_ps(along, base + i * lq + p0) : _mm512_setzero_ps();
        transpose16(r);
        for (std::int64_t c = 0; c < n; ++c) _mm512_storeu_ps(panel + (p0 + c) * 32 + 16 * v, r[c]);
      }
    } else {
      const auto mask = static_cast<__mmask16>((1u << have) - 1u);
      for (std::int64_t p = 0; p < kc; ++p) _mm512_storeu_ps(panel + p * 32 + 16 * v, _mm512_maskz_loadu_ps(mask, q + p * lq + 16 * v));
    }
  }
}

}  // namespace

ATHLETES_AVX512 void row_major_gemm_avx512(bool transpose_p, bool transpose_q, std::int64_t M, std::int64_t N, std::int64_t K,
                                           const float* P, std::int64_t lp, const float* Q, std::int64_t lq, bool accumulate, float* C,
                                           std::int64_t ldc) {
  thread_local std::vector<float> packed;
  const std::int64_t panels = (N + 31) / 32;
  for (std::int64_t k0 = 0; k0 < K; k0 += kBlock) {
    const std::int64_t kc = std::min(kBlock, K - k0);
    const bool add = accumulate || k0 > 0;
    // Q's rows are the panels' as they lie, unless Q is stored transposed or a panel is ragged:
    // those are packed once per block, before the row blocks that all use them.
    if (transpose_q || N % 16 != 0) packed.resize(static_cast<std::size_t>(panels * kc * 32));
    for (std::int64_t j = 0; j < panels; ++j) {
      const std::int64_t j0 = 32 * j, columns = std::min<std::int64_t>(32, N - j0);
      if (transpose_q || columns % 16 != 0)
        pack_panel(transpose_q, transpose_q ? Q + j0 * lq + k0 : Q + k0 * lq + j0, lq, kc, columns, packed.data() + j * kc * 32);
    }
    // Rows of C in blocks whose P (kRowBlock × kc) stays in the cache across all the panels.
    for (std::int64_t i0 = 0; i0 < M; i0 += kRowBlock) {
      const std::int64_t rows = std::min(kRowBlock, M - i0);
      const float* P_block = transpose_p ? P + k0 * lp + i0 : P + i0 * lp + k0;
      for (std::int64_t j = 0; j < panels; ++j) {
        const std::int64_t j0 = 32 * j, columns = std::min<std::int64_t>(32, N - j0);
        const int vectors = columns > 16 ? 2 : 1;
        const auto last = static_cast<__mmask16>((1u << (columns - 16 * (vectors - 1))) - 1u);
        const bool own = transpose_q || columns % 16 != 0;
        const float* q = own ? packed.data() + j * kc * 32 : Q + k0 * lq + j0;
        const std::int64_t ls = own ? 32 : lq;
        float* c = C + i0 * ldc + j0;
        if (transpose_p) {
          if (vectors == 2) panel_rows<true, 2>(rows, kc, P_block, lp, q, ls, add, c, ldc, last);
          else panel_rows<true, 1>(rows, kc, P_block, lp, q, ls, add, c, ldc, last);
        } else {
          if (vectors == 2) panel_rows<false, 2>(rows, kc, P_block, lp, q, ls, add, c, ldc, last);
          else panel_rows<false, 1>(rows, kc, P_block, lp, q, ls, add, c, ldc, last);
        }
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
