// The thesis's Table 4.1: the batched Hessian and Jacobian of f(x) = Σ 2x³ − x² for B = 256,
// D = 1000: through the generic dense B×D×D paths (one product per dimension, nothing exploits
// that this Hessian is diagonal), and from its declared sparsity pattern (hessian_sparse: the
// identity, one Hessian-vector product, the dense result written once). Prints the median of
// several runs of each method, and beside them the memory bound: writing the 1 GB result once.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/run_config.hpp"

using namespace athletes;

namespace {

template <class F>
double median_seconds(int runs, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    auto start = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

at::Tensor f(const at::Tensor& x) { return (2 * x.pow(3) - x.pow(2)).sum(1); }

}  // namespace

int main(int argc, char** argv) {
  apply_thread_count(1);
  const std::int64_t B = 256, D = 1000;
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  torch::manual_seed(0);
  auto x = torch::randn({B, D});
  // Correctness first: the exact Hessian is diag(12x − 2).
  auto d = hessian_autograd(f, x);
  const double err = (d.hessian - torch::diag_embed(12 * x - 2)).abs().max().item<double>();
  std::printf("Table 4.1  f(x) = sum 2x^3 - x^2, B = %lld, D = %lld, float32, one thread (max |H - exact| = %.2e)\n",
              static_cast<long long>(B), static_cast<long long>(D), err);
  std::printf("%-34s %12s %16s\n", "method", "median", "Python 1.13 here");
  const double hess = median_seconds(5, [&] { hessian_autograd(f, x); });
  std::printf("%-34s %10.3f s %16s\n", "Hessian, batched autograd", hess, "0.79 s");
  const at::Tensor identity = torch::eye(D, torch::kBool);
  const double sparse_err = (hessian_sparse(f, x, identity).hessian - torch::diag_embed(12 * x - 2)).abs().max().item<double>();
  const double sparse = median_seconds(5, [&] { hessian_sparse(f, x, identity); });
  std::printf("%-34s %10.3f s %16s   (max |H - exact| = %.2e)\n", "Hessian, sparse (pattern: diagonal)", sparse, "-", sparse_err);
  // The floor of any method that returns the dense B×D×D result: allocating and writing it once.
  const double write = median_seconds(5, [&] { at::zeros({B, D, D}); });
  std::printf("%-34s %10.3f s %16s   (%.2f GB/s)\n", "memory bound: write B*D*D once", write, "-",
              4.0 * B * D * D / write / 1e9);
  const double jac = median_seconds(21, [&] { jacobian_autograd(f, x); });
  std::printf("%-34s %9.3f ms %16s\n", "Jacobian, batched autograd", 1e3 * jac, "0.5 ms");
  if (!quick) {
    const double loop = median_seconds(1, [&] { hessian_loop(f, x); });
    std::printf("%-34s %10.3f s %16s\n", "Hessian, per-sample loop", loop, "14.9 s");
    const double jloop = median_seconds(3, [&] { jacobian_loop(f, x); });
    std::printf("%-34s %9.3f ms %16s\n", "Jacobian, per-sample loop", 1e3 * jloop, "");
  }
  return 0;
}
