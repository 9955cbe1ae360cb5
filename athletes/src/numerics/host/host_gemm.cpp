#include "athletes/numerics/host_gemm.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "host_gemm_avx512.hpp"

// Fortran BLAS: present in every BLAS (OpenBLAS, reference), unlike CBLAS's header.
extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

namespace athletes {
namespace {

void blas_gemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda,
               const float* b, std::int64_t ldb, bool accumulate, float* c, std::int64_t ldc) {
  const int mi = static_cast<int>(m), ni = static_cast<int>(n), ki = static_cast<int>(k);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const float one = 1.0f, beta = accumulate ? 1.0f : 0.0f;
  sgemm_(transpose_a ? "T" : "N", transpose_b ? "T" : "N", &mi, &ni, &ki, &one, a, &la, b, &lb, &beta, c, &lc);
}

HostGemmKernel choose_kernel() {
  const char* asked = std::getenv("ATHLETES_HOST_GEMM");
  const std::string name = asked ? asked : "";
  if (name == "blas") return HostGemmKernel::blas;
  if (name == "avx512") {
    if (!host_gemm_supported(HostGemmKernel::avx512))
      throw std::runtime_error("ATHLETES_HOST_GEMM=avx512, but this CPU (or build) has no AVX-512F");
    return HostGemmKernel::avx512;
  }
  if (!name.empty()) throw std::runtime_error("ATHLETES_HOST_GEMM=" + name + ": expected `blas` or `avx512` (or unset: the best supported)");
  return host_gemm_supported(HostGemmKernel::avx512) ? HostGemmKernel::avx512 : HostGemmKernel::blas;
}

}  // namespace

bool host_gemm_supported(HostGemmKernel kernel) {
  if (kernel == HostGemmKernel::blas) return true;
#if defined(__x86_64__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");  // also checks that the OS saves the AVX-512 state
#else
  return false;
#endif
}

HostGemmKernel host_gemm_kernel() {
  static const HostGemmKernel chosen = choose_kernel();
  return chosen;
}

std::string_view host_gemm_kernel_name(HostGemmKernel kernel) { return kernel == HostGemmKernel::avx512 ? "avx512" : "blas"; }

void host_gemm_on(HostGemmKernel kernel, bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k,
                  const float* a, std::int64_t lda, const float* b, std::int64_t ldb, bool accumulate, float* c, std::int64_t ldc) {
  if (m == 0 || n == 0) return;
  if (kernel == HostGemmKernel::blas) return blas_gemm(transpose_a, transpose_b, m, n, k, a, lda, b, ldb, accumulate, c, ldc);
  if (k == 0) {
    if (!accumulate)
      for (std::int64_t j = 0; j < n; ++j) std::fill(c + j * ldc, c + j * ldc + m, 0.0f);
    return;
  }
  // Column-major C [m, n] is row-major Cᵀ [n, m] = op(B)ᵀ op(A)ᵀ, and a column-major operand is
  // its transpose stored row-major: op(B)ᵀ is B's storage read as is when B is not transposed.
  detail::row_major_gemm_avx512(/*transpose_p=*/transpose_b, /*transpose_q=*/transpose_a, n, m, k, b, ldb, a, lda, accumulate, c, ldc);
}

void host_gemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a, std::int64_t lda,
               const float* b, std::int64_t ldb, bool accumulate, float* c, std::int64_t ldc) {
  host_gemm_on(host_gemm_kernel(), transpose_a, transpose_b, m, n, k, a, lda, b, ldb, accumulate, c, ldc);
}

}  // namespace athletes
