#include "worlds/lnn/mlp_lagrangian.hpp"

#include <ATen/ATen.h>

namespace athletes {
namespace {

// g(a), g'(a), g''(a) (g'' undefined: zero).
std::tuple<at::Tensor, at::Tensor, at::Tensor> activation_derivatives(const at::Tensor& a, WorldActivation act) {
  switch (act) {
    case WorldActivation::softplus: {
      auto s = at::sigmoid(a);
      return {at::softplus(a), s, s * (1 - s)};
    }
    case WorldActivation::tanh: {
      auto t = at::tanh(a);
      auto d = 1 - t * t;
      return {t, d, -2 * t * d};
    }
    case WorldActivation::relu: return {at::relu(a), (a > 0).to(a.scalar_type()), at::Tensor()};
    case WorldActivation::leaky_relu:
      return {at::leaky_relu(a, 0.01), at::where(a > 0, at::ones_like(a), at::full_like(a, 0.01)), at::Tensor()};
    case WorldActivation::elu: {
      auto e = at::exp(at::clamp_max(a, 0));
      auto pos = a > 0;
      return {at::elu(a), at::where(pos, at::ones_like(e), e), at::where(pos, at::zeros_like(e), e)};
    }
  }
  return {a, at::ones_like(a), at::Tensor()};
}

// W applied to each direction of a Jacobian [B, H, D] -> [B, O, D], as one matrix product.
at::Tensor apply_to_directions(const at::Tensor& W, const at::Tensor& J) {
  return at::matmul(J.transpose(1, 2), W.t()).transpose(1, 2);
}

}  // namespace

Derivatives mlp_scalar_derivatives(const Mlp& net, const Dense& head, const Jet& z) {
  const std::size_t hidden = net.layers.size() - 1;
  std::vector<at::Tensor> J(hidden), g1(hidden), g2(hidden);
  at::Tensor h = z.value, Jh = z.jacobian;
  for (std::size_t l = 0; l < hidden; ++l) {
    const Dense& layer = net.layers[l];
    const at::Tensor a = ops::linear(h, layer.W, layer.b);
    J[l] = apply_to_directions(layer.W, Jh);  // ∂a_l/∂x [B, H, D]
    auto [g, d1, d2] = activation_derivatives(a, net.activation);
    g1[l] = d1;
    g2[l] = d2;
    h = g;
    Jh = d1.unsqueeze(2) * J[l];
  }
  // Backward sweep of adjoints from L = h · w + b.
  at::Tensor delta = head.W.reshape({1, -1}).expand({h.size(0), h.size(1)});  // ∂L/∂h_last
  const std::int64_t D = z.inputs();
  at::Tensor hessian = at::zeros({h.size(0), D, D}, h.options());
  at::Tensor dz;
  for (std::size_t l = hidden; l-- > 0;) {
    if (g2[l].defined()) {
      const at::Tensor weights = (delta * g2[l]).unsqueeze(2);          // [B, H, 1]
      hessian = hessian + at::bmm((J[l] * weights).transpose(1, 2), J[l]);  // J_lᵀ diag(·) J_l
    }
    const at::Tensor da = delta * g1[l];  // ∂L/∂a_l
    delta = at::mm(da, net.layers[l].W);  // ∂L/∂h_{l-1}
  }
  dz = delta;  // ∂L/∂z [B, F]
  Derivatives d;
  d.gradient = at::bmm(dz.unsqueeze(1), z.jacobian).squeeze(1);
  if (z.hessian.defined()) {
    const std::int64_t B = dz.size(0), F = dz.size(1);
    hessian = hessian + at::bmm(dz.unsqueeze(1), z.hessian.reshape({B, F, D * D})).reshape({B, D, D});
  }
  d.hessian = hessian;
  return d;
}

}  // namespace athletes
