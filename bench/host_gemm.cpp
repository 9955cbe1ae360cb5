// host_gemm's kernels side by side (host_gemm.hpp): GFLOP per CPU second of Debian's OpenBLAS
// (its Fortran sgemm_, the kernels this machine's OPENBLAS_CORETYPE selects) and of our AVX-512
// kernel, on the products a default LBPO run spends its product time in (recorded by wrapping
// sgemm_ over 8,192 steps of `athletes train`, 429 GFLOP in all; each shape's share printed).
// Column-major as BLAS sees them; medians of 5 batches.
// Usage: host_gemm
#include <cstdio>
#include <vector>

#include "athletes/run_config.hpp"
#include "gemm_rate.hpp"

using namespace athletes;

int main() {
  apply_thread_count(1);  // OpenBLAS would otherwise spread a product over both cores
  struct Shape {
    bool ta, tb;
    std::int64_t m, n, k;
    bool accumulate;
    double share;  // % of the run's product FLOP
  };
  // Its eight largest shapes, and four thin ones (an inner dimension of 3 or 15, 128 rows): 52.6 %
  // of the run's product FLOP together.
  const std::vector<Shape> shapes{
      {true, false, 64, 6144, 64, false, 7.7}, {false, true, 64, 64, 6144, false, 7.6}, {false, false, 64, 6144, 64, false, 7.6},
      {false, false, 64, 1024, 64, false, 6.4}, {true, false, 64, 3200, 64, false, 5.9}, {false, false, 64, 229, 64, false, 5.5},
      {false, true, 64, 64, 229, true, 5.0},    {true, false, 64, 256, 64, false, 4.1},  {true, false, 64, 2048, 15, false, 1.2},
      {false, false, 15, 1024, 64, false, 0.9}, {true, false, 64, 6144, 3, false, 0.4},  {true, false, 64, 128, 64, false, 0.3},
      // lnn_step's CartPole and Hopper sizes (256 wide, 4,096 rows × 4 or 8 stacked directions): not in the run.
      {true, false, 256, 16384, 256, false, 0.0}, {true, false, 256, 32768, 256, false, 0.0},
  };
  std::printf("host_gemm, float32, one thread: GFLOP per CPU second of the process (median of 5), this CPU's kernels: %s\n",
              host_gemm_supported(HostGemmKernel::avx512) ? "BLAS and AVX-512" : "BLAS only");
  std::printf("%-3s %6s %6s %6s %4s %10s %10s %7s  %s\n", "op", "m", "n", "k", "acc", "BLAS", "AVX-512", "ratio", "share of the run");
  for (const Shape& s : shapes) {
    const std::int64_t lda = s.ta ? s.k : s.m, ldb = s.tb ? s.n : s.k;
    std::vector<float> a(static_cast<std::size_t>(lda * (s.ta ? s.m : s.k)), 0.5f), b(static_cast<std::size_t>(ldb * (s.tb ? s.k : s.n)), 0.25f);
    std::vector<float> c(static_cast<std::size_t>(s.m * s.n), 0.0f);
    auto rate = [&](HostGemmKernel kernel) {
      return bench::gflops_of(s.m, s.k, s.n, [&] { host_gemm_on(kernel, s.ta, s.tb, s.m, s.n, s.k, a.data(), lda, b.data(), ldb, s.accumulate, c.data(), s.m); });
    };
    const double blas = rate(HostGemmKernel::blas);
    const double avx512 = host_gemm_supported(HostGemmKernel::avx512) ? rate(HostGemmKernel::avx512) : 0.0;
    std::printf("%c%c  %6lld %6lld %6lld %4d %10.1f %10.1f %6.2fx  %5.1f %%\n", s.ta ? 'T' : 'N', s.tb ? 'T' : 'N', static_cast<long long>(s.m),
                static_cast<long long>(s.n), static_cast<long long>(s.k), s.accumulate ? 1 : 0, blas, avx512, avx512 / blas, s.share);
  }
  return 0;
}
