#pragma once
// The float32 product rates the benches' FLOP bounds divide by, measured in the same run:
// host_gemm's kernels (what the host paths run) and at::mm (OpenBLAS, what autograd runs).
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "athletes/numerics/host_gemm.hpp"

namespace athletes::bench {

inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// GFLOP per CPU second of `product` (2·m·k·n FLOP a call): median of 5 batches of ~0.2 s.
template <class Product>
double gflops_of(std::int64_t m, std::int64_t k, std::int64_t n, Product&& product) {
  const double flop = 2.0 * static_cast<double>(m * k * n);
  const int reps = std::max(3, static_cast<int>(2e10 / flop));  // ~0.2 s at 100 GFLOP/s
  product();  // warm-up
  std::vector<double> rates;
  for (int run = 0; run < 5; ++run) {
    const double t0 = process_cpu_seconds();
    for (int r = 0; r < reps; ++r) product();
    rates.push_back(flop * reps / std::max(process_cpu_seconds() - t0, 1e-6) / 1e9);
  }
  std::sort(rates.begin(), rates.end());
  return rates[2];
}

/// Row-major [m, k] × [k, n] on one of host_gemm's kernels.
inline double host_gemm_gflops(HostGemmKernel kernel, std::int64_t m, std::int64_t k, std::int64_t n) {
  std::vector<float> a(static_cast<std::size_t>(m * k), 0.5f), b(static_cast<std::size_t>(k * n), 0.25f), c(static_cast<std::size_t>(m * n));
  // Column-major C [n, m] = B [n, k] · A [k, m] is row-major C = A · B.
  return gflops_of(m, k, n, [&] { host_gemm_on(kernel, false, false, n, m, k, b.data(), n, a.data(), k, false, c.data(), n); });
}

}  // namespace athletes::bench
