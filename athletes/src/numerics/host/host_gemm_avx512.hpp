#pragma once
// The AVX-512 kernel behind host_gemm (host_gemm.hpp), row-major: C [M, N] (+)= P [M, K] · Q [K, N],
// where P is stored [M, K] with row stride lp, or transposed ([K, M], stride lp) when
// transpose_p; likewise Q ([K, N] or, transposed, [N, K], stride lq). C's row stride is ldc.
// Only to be called where the CPU has AVX-512F (host_gemm_supported).
#include <cstdint>

namespace athletes::detail {

void row_major_gemm_avx512(bool transpose_p, bool transpose_q, std::int64_t M, std::int64_t N, std::int64_t K, const float* P,
                           std::int64_t lp, const float* Q, std::int64_t lq, bool accumulate, float* C, std::int64_t ldc);

}  // namespace athletes::detail
