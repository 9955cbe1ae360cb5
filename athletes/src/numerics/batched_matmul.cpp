#include "athletes/numerics/batched_matmul.hpp"

#include <ATen/ATen.h>

namespace athletes {

namespace {
// The elementwise path materialises batch · M · K · N products: used up to this many (256 MB of
// float32), and only where a per-sample product is small enough that bmm would loop over samples.
constexpr std::int64_t kMaxElementwise = std::int64_t{1} << 26;
}  // namespace

at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b) {
  if (a.dim() < 2 || b.dim() < 2) return at::matmul(a, b);
  if (b.dim() == 2) return at::matmul(a, b);  // folded into one mm by matmul itself
  if (a.dim() == 2)  // W [M, K] @ b [..., K, N] = (bᵀ [..., N, K] @ Wᵀ)ᵀ: one mm over all rows
    return at::matmul(b.transpose(-1, -2), a.t()).transpose(-1, -2);
  const std::int64_t M = a.size(-2), K = a.size(-1), N = b.size(-1);
  std::int64_t batch = 1;
  const auto batch_a = a.sizes().slice(0, a.dim() - 2), batch_b = b.sizes().slice(0, b.dim() - 2);
  const std::vector<std::int64_t> shape = at::infer_size(batch_a, batch_b);
  for (auto s : shape) batch *= s;
  // bmm's own loop is right for large per-sample products; small ones go elementwise.
  const bool small_outer = M * N <= 64 || M <= 4 || N <= 4;
  if (!small_outer || batch * M * K * N > kMaxElementwise) return at::matmul(a, b);
  // The inner index K innermost and contiguous in both factors, so the product and the sum
  // over K run as vectorised passes (with a size-1 or size-N dimension innermost, libtorch's
  // broadcast loop cannot vectorise).
  const at::Tensor left = a.unsqueeze(-2).contiguous();                     // [..., M, 1, K]
  const at::Tensor right = b.transpose(-1, -2).contiguous().unsqueeze(-3);  // [..., 1, N, K]
  return (left * right).sum(-1);
}

}  // namespace athletes
