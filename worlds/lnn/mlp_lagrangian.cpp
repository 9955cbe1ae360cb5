#include "worlds/lnn/mlp_lagrangian.hpp"

#include <ATen/ATen.h>

#include "athletes/numerics/batched_matmul.hpp"

namespace athletes {
namespace {

// g(a), g'(a), g''(a) (g'' undefined: zero).
std::tuple<at::Tensor, at::Tensor, at::Tensor> activation_derivatives(const at::Tensor& a, Activation act) {
  switch (act) {
    case Activation::softplus: {
      auto s = at::sigmoid(a);
      return {at::softplus(a), s, s * (1 - s)};
    }
    case Activation::tanh: {
      auto t = at::tanh(a);
      auto d = 1 - t * t;
      return {t, d, -2 * t * d};
    }
    case Activation::relu: return {at::relu(a), (a > 0).to(a.scalar_type()), at::Tensor()};
    case Activation::leaky_relu:
      return {at::leaky_relu(a, 0.01), at::where(a > 0, at::ones_like(a), at::full_like(a, 0.01)), at::Tensor()};
    case Activation::elu: {
      auto e = at::exp(at::clamp_max(a, 0));
      auto pos = a > 0;
      return {at::elu(a), at::where(pos, at::ones_like(e), e), at::where(pos, at::zeros_like(e), e)};
    }
  }
  return {a, at::ones_like(a), at::Tensor()};
}

// z's value [B, F], its derivatives in D directions (J [B, F, D], H [B, F, D, D] or undefined) and
// its full Jacobian [B, F, inputs] (for the gradient, which every direction needs).
Derivatives contract(const Mlp& net, const Dense& head, const at::Tensor& value, const at::Tensor& jacobian,
                     const at::Tensor& hessian_z, const at::Tensor& full_jacobian) {
  const std::size_t hidden = net.layers.size() - 1;
  const std::int64_t B = value.size(0), D = jacobian.size(2);
  // Value and directions are stacked row-wise, [B, 1 + D, width]: each layer is then one
  // contiguous matrix product for the value and all D directional derivatives together.
  std::vector<at::Tensor> J(hidden), g1(hidden), g2(hidden);  // J_l = ∂a_l/∂x, direction-major [B, D, H]
  at::Tensor stacked = at::cat({value.unsqueeze(1), jacobian.transpose(1, 2)}, 1);
  for (std::size_t l = 0; l < hidden; ++l) {
    const Dense& layer = net.layers[l];
    const std::int64_t H = layer.W.size(0);
    const at::Tensor out = at::mm(stacked.reshape({B * (1 + D), stacked.size(2)}), layer.W.t()).reshape({B, 1 + D, H});
    const at::Tensor a = out.select(1, 0) + layer.b;
    J[l] = out.narrow(1, 1, D);
    auto [g, d1, d2] = activation_derivatives(a, net.activation);
    g1[l] = d1;
    g2[l] = d2;
    if (l + 1 < hidden) stacked = at::cat({g.unsqueeze(1), d1.unsqueeze(1) * J[l]}, 1);
  }
  // Backward sweep of adjoints from L = h · w + b.
  at::Tensor delta = head.W.reshape({1, -1}).expand({B, head.W.size(1)});  // ∂L/∂h_last
  at::Tensor hessian;
  for (std::size_t l = hidden; l-- > 0;) {
    if (g2[l].defined()) {
      const at::Tensor weights = (delta * g2[l]).unsqueeze(1);  // [B, 1, H]
      const at::Tensor term = batched_matmul(J[l] * weights, J[l].transpose(1, 2));  // J_lᵀ diag(·) J_l, [B, D, D]
      hessian = hessian.defined() ? hessian + term : term;
    }
    const at::Tensor da = delta * g1[l];  // ∂L/∂a_l
    delta = at::mm(da, net.layers[l].W);  // ∂L/∂h_{l-1}
  }
  if (!hessian.defined()) hessian = at::zeros({B, D, D}, value.options());
  const at::Tensor dz = delta;  // ∂L/∂z [B, F]
  Derivatives d;
  d.gradient = batched_matmul(dz.unsqueeze(1), full_jacobian).squeeze(1);
  if (hessian_z.defined()) {
    const std::int64_t F = dz.size(1);
    hessian = hessian + batched_matmul(dz.unsqueeze(1), hessian_z.reshape({B, F, D * D})).reshape({B, D, D});
  }
  d.hessian = hessian;
  return d;
}

}  // namespace

Derivatives mlp_scalar_derivatives(const Mlp& net, const Dense& head, const Jet& z) {
  return contract(net, head, z.value, z.jacobian, z.hessian, z.jacobian);
}

Derivatives mlp_scalar_directional(const Mlp& net, const Dense& head, const Jet& z, const at::Tensor& directions) {
  const at::Tensor J = batched_matmul(z.jacobian, directions);  // [B, F, K]
  at::Tensor H;
  if (z.hessian.defined()) {  // Uᵀ H_f U for every feature f: [B, F, K, K]
    const at::Tensor HU = batched_matmul(z.hessian, directions.unsqueeze(1));
    H = batched_matmul(directions.transpose(1, 2).unsqueeze(1), HU);
  }
  return contract(net, head, z.value, J, H, z.jacobian);
}

}  // namespace athletes
