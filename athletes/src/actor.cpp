#include <ATen/ATen.h>
#include <torch/csrc/autograd/autograd.h>

#include "athletes/batched_matmul.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

Jet Actor::physical_input_jet(const Jet& x) const {
  // u(x(z)) by the chain rule, with u's own derivatives in x from autograd:
  //   J_u = G J_x,   H_u = Σ_d G_d H_x[d] + J_xᵀ (∂²u/∂x²) J_x.
  at::AutoGradMode grad_mode(true);
  const at::Tensor xin = x.value.requires_grad() ? x.value : x.value.detach().requires_grad_(true);
  const at::Tensor u = physical_input(xin);
  const std::int64_t B = u.size(0), U = u.size(1), D = xin.size(1);
  std::vector<at::Tensor> gradients, hessians;
  for (std::int64_t k = 0; k < U; ++k) {
    auto g = torch::autograd::grad({u.select(1, k).sum()}, {xin}, {}, true, true, true)[0];
    if (!g.defined()) g = at::zeros_like(xin);
    std::vector<at::Tensor> rows;
    for (std::int64_t d = 0; d < D; ++d) {
      auto r = g.requires_grad() ? torch::autograd::grad({g.select(1, d).sum()}, {xin}, {}, true, true, true)[0] : at::Tensor();
      rows.push_back(r.defined() ? r : at::zeros_like(xin));
    }
    gradients.push_back(g);
    hessians.push_back(at::stack(rows, 1));
  }
  const at::Tensor G = at::stack(gradients, 1);    // [B, U, D]
  const at::Tensor Hu = at::stack(hessians, 1);    // [B, U, D, D]
  Jet y;
  y.value = u;
  y.jacobian = batched_matmul(G, x.jacobian);          // [B, U, K]
  const std::int64_t K = x.inputs();
  // J_xᵀ Hu J_x per output: [B, U, K, K].
  const auto Jx = x.jacobian.unsqueeze(1);         // [B, 1, D, K]
  y.hessian = batched_matmul(batched_matmul(Jx.transpose(2, 3), Hu), Jx);
  if (x.hessian.defined())
    y.hessian = y.hessian + batched_matmul(G, x.hessian.reshape({B, D, K * K})).reshape({B, U, K, K});
  return y;
}

}  // namespace athletes
