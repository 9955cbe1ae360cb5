// host_gemm's kernels against a float64 product: every transposition, with and without
// accumulation, ragged shapes around the AVX-512 kernel's tiles (12 or 16 rows, 16 or 32
// columns) and packed blocks (256 inner elements), padded leading dimensions.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "athletes/numerics/host_gemm.hpp"

namespace {

using athletes::HostGemmKernel;

struct Product {
  bool ta, tb;
  std::int64_t m, n, k;
  bool accumulate;
};

// The largest |C − C_ref| / (Σ_p |op(A)_ip op(B)_pj| + |C₀_ij|) over C, and whether C's padding
// (rows m..ldc of each column) was left as it was.
struct Check {
  double relative_error = 0;
  bool padding_untouched = true;
};

Check run(HostGemmKernel kernel, const Product& p, std::mt19937& rng) {
  std::normal_distribution<float> normal;
  const std::int64_t lda = (p.ta ? p.k : p.m) + 3, ldb = (p.tb ? p.n : p.k) + 2, ldc = p.m + 5;
  std::vector<float> a(static_cast<std::size_t>(lda * (p.ta ? p.m : p.k))), b(static_cast<std::size_t>(ldb * (p.tb ? p.k : p.n)));
  std::vector<float> c(static_cast<std::size_t>(ldc * p.n));
  for (float& x : a) x = normal(rng);
  for (float& x : b) x = normal(rng);
  for (float& x : c) x = normal(rng);
  const std::vector<float> c0 = c;
  athletes::host_gemm_on(kernel, p.ta, p.tb, p.m, p.n, p.k, a.data(), lda, b.data(), ldb, p.accumulate, c.data(), ldc);
  Check check;
  for (std::int64_t j = 0; j < p.n; ++j) {
    for (std::int64_t i = 0; i < p.m; ++i) {
      double sum = p.accumulate ? c0[j * ldc + i] : 0.0, scale = p.accumulate ? std::fabs(c0[j * ldc + i]) : 0.0;
      for (std::int64_t q = 0; q < p.k; ++q) {
        const double x = p.ta ? a[i * lda + q] : a[q * lda + i], y = p.tb ? b[q * ldb + j] : b[j * ldb + q];
        sum += x * y;
        scale += std::fabs(x * y);
      }
      const double error = std::fabs(c[j * ldc + i] - sum) / std::max(scale, 1e-30);
      check.relative_error = std::max(check.relative_error, std::isnan(error) ? 1.0 : error);
    }
    for (std::int64_t i = p.m; i < ldc; ++i) check.padding_untouched = check.padding_untouched && c[j * ldc + i] == c0[j * ldc + i];
  }
  return check;
}

std::vector<HostGemmKernel> kernels() {
  std::vector<HostGemmKernel> all{HostGemmKernel::blas};
  if (athletes::host_gemm_supported(HostGemmKernel::avx512)) all.push_back(HostGemmKernel::avx512);
  return all;
}

}  // namespace

TEST_CASE("host_gemm's kernels agree with a float64 product on every shape and transposition", "[nn][host_gemm]") {
  // m and n: C's column-major rows and columns (the AVX-512 kernel's row-major columns and rows).
  const std::vector<std::array<std::int64_t, 3>> shapes{
      {1, 1, 1},    {64, 6144, 64}, {64, 64, 6144}, {64, 229, 64}, {15, 1024, 64}, {64, 2048, 15}, {3, 64, 700},
      {64, 300, 3}, {16, 12, 256},  {32, 24, 257},  {17, 13, 1},   {33, 25, 513},  {31, 7, 40},    {48, 37, 19}};
  std::mt19937 rng(7);
  for (HostGemmKernel kernel : kernels())
    for (const auto& s : shapes)
      for (int t = 0; t < 8; ++t) {
        const Product p{(t & 1) != 0, (t & 2) != 0, s[0], s[1], s[2], (t & 4) != 0};
        const Check c = run(kernel, p, rng);
        INFO(athletes::host_gemm_kernel_name(kernel) << " transpose " << p.ta << p.tb << " m " << p.m << " n " << p.n << " k " << p.k
                                                     << " accumulate " << p.accumulate);
        // Float32 rounding of the sum, relative to Σ|terms| (measured ≤ 2e-7 at k = 6144).
        CHECK(c.relative_error < 2e-6);
        CHECK(c.padding_untouched);
      }
}

TEST_CASE("host_gemm without accumulation only writes C, and NaNs in the operands reach C", "[nn][host_gemm]") {
  for (HostGemmKernel kernel : kernels()) {
    INFO(athletes::host_gemm_kernel_name(kernel));
    const std::int64_t m = 20, n = 14, k = 9;
    std::vector<float> a(m * k, 1.0f), b(k * n, 2.0f), c(m * n, std::numeric_limits<float>::quiet_NaN());
    athletes::host_gemm_on(kernel, false, false, m, n, k, a.data(), m, b.data(), k, false, c.data(), m);
    for (float x : c) CHECK(x == 18.0f);
    a[3] = std::numeric_limits<float>::quiet_NaN();  // row 3 of A, column 0
    athletes::host_gemm_on(kernel, false, false, m, n, k, a.data(), m, b.data(), k, false, c.data(), m);
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < m; ++i) CHECK(std::isnan(c[j * m + i]) == (i == 3));
    // An empty inner dimension: C = 0, or C unchanged when accumulating.
    athletes::host_gemm_on(kernel, false, false, m, n, 0, a.data(), m, b.data(), 1, false, c.data(), m);
    for (float x : c) CHECK(x == 0.0f);
    std::fill(c.begin(), c.end(), 5.0f);
    athletes::host_gemm_on(kernel, false, false, m, n, 0, a.data(), m, b.data(), 1, true, c.data(), m);
    for (float x : c) CHECK(x == 5.0f);
  }
}

TEST_CASE("host_gemm runs the AVX-512 kernel where the CPU has it", "[nn][host_gemm]") {
  const char* asked = std::getenv("ATHLETES_HOST_GEMM");
  const HostGemmKernel expected = asked && std::string(asked) == "blas" ? HostGemmKernel::blas
                                  : athletes::host_gemm_supported(HostGemmKernel::avx512) ? HostGemmKernel::avx512
                                                                                           : HostGemmKernel::blas;
  CHECK(athletes::host_gemm_kernel() == expected);
}
