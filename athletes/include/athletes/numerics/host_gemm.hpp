#pragma once
// The float32 matrix product every host kernel is built on (HostMlp, the MLP jets, LNNc's
// Lagrangian passes), in BLAS's column-major convention.
//
// Why a kernel of our own: these products are small and thin — an inner dimension of 3 to 256,
// one side 64 or 256 wide — and Debian's OpenBLAS 0.3.21 runs them at 6–100 GFLOP/s on its AVX2
// kernels, packing both operands and clearing C first on every call. Where the CPU has AVX-512,
// host_gemm runs a register-tiled AVX-512 kernel instead (host_gemm_avx512.cpp): only the small
// operand is packed, C is written once. Measured on this project's machines, 1.4–2.4x OpenBLAS
// on the 64-wide products, up to 8x where the inner dimension is below 16 (bench/host_gemm).
// OpenBLAS's own AVX-512 kernels are not an option: older builds compute wrong results or crash
// on some of these CPUs, so their environments pin OPENBLAS_CORETYPE to Haswell.
#include <cstdint>
#include <string_view>

namespace athletes {

enum class HostGemmKernel { blas, avx512 };

/// C = op(A) op(B) (+ C if accumulate), column-major as BLAS sees it (alpha 1; beta 0 or 1, and
/// with beta 0 C is only written, as in BLAS). Runs host_gemm_kernel().
void host_gemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a,
               std::int64_t lda, const float* b, std::int64_t ldb, bool accumulate, float* c, std::int64_t ldc);

/// The same product on a given kernel (the tests hold both to a float64 reference; benches A/B).
void host_gemm_on(HostGemmKernel kernel, bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k,
                  const float* a, std::int64_t lda, const float* b, std::int64_t ldb, bool accumulate, float* c, std::int64_t ldc);

/// Whether this build and CPU can run the kernel (blas always can).
bool host_gemm_supported(HostGemmKernel kernel);

/// The kernel host_gemm runs in this process: AVX-512 where supported, BLAS otherwise or when
/// the environment says ATHLETES_HOST_GEMM=blas (ATHLETES_HOST_GEMM=avx512 insists on AVX-512 and
/// is an error where it is not supported). Chosen once.
HostGemmKernel host_gemm_kernel();

std::string_view host_gemm_kernel_name(HostGemmKernel kernel);

}  // namespace athletes
