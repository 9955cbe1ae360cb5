#include "athletes/numerics/derivatives.hpp"

#include <torch/csrc/autograd/autograd.h>
#include <ATen/ATen.h>

#include "athletes/numerics/batched_matmul.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace athletes {
namespace {

// A fresh leaf (or, under create_graph, a differentiable alias) of x to differentiate at.
at::Tensor input_of(const at::Tensor& x, bool create_graph) {
  if (create_graph && x.requires_grad()) return x;  // keep the graph to x's own inputs
  return x.detach().requires_grad_(true);
}

}  // namespace

at::Tensor jacobian_loop(const ScalarFunction& f, const at::Tensor& x) {
  at::AutoGradMode grad_mode(true);
  const std::int64_t B = x.size(0);
  auto out = at::empty_like(x);
  for (std::int64_t b = 0; b < B; ++b) {
    auto xb = x.narrow(0, b, 1).detach().requires_grad_(true);
    auto g = torch::autograd::grad({f(xb).sum()}, {xb});
    out.narrow(0, b, 1).copy_(g[0]);
  }
  return out;
}

Derivatives hessian_loop(const ScalarFunction& f, const at::Tensor& x) {
  at::AutoGradMode grad_mode(true);
  const std::int64_t B = x.size(0), D = x.size(1);
  Derivatives d{at::empty_like(x), at::empty({B, D, D}, x.options())};
  for (std::int64_t b = 0; b < B; ++b) {
    auto xb = x.narrow(0, b, 1).detach().requires_grad_(true);
    auto g = torch::autograd::grad({f(xb).sum()}, {xb}, {}, true, true)[0];
    d.gradient.narrow(0, b, 1).copy_(g.detach());
    for (std::int64_t i = 0; i < D; ++i) {
      auto row = torch::autograd::grad({g.select(1, i).sum()}, {xb}, {}, true)[0];
      d.hessian[b][i].copy_(row[0]);
    }
  }
  return d;
}

at::Tensor jacobian_autograd(const ScalarFunction& f, const at::Tensor& x, bool create_graph) {
  at::AutoGradMode grad_mode(true);
  auto xi = input_of(x, create_graph);
  // Samples are independent, so the gradient of the sum holds every sample's gradient.
  auto g = torch::autograd::grad({f(xi).sum()}, {xi}, {}, create_graph, create_graph)[0];
  return create_graph ? g : g.detach();
}

Derivatives hessian_autograd(const ScalarFunction& f, const at::Tensor& x, bool create_graph) {
  at::AutoGradMode grad_mode(true);
  const std::int64_t B = x.size(0), D = x.size(1);
  auto xi = input_of(x, create_graph);
  auto g = torch::autograd::grad({f(xi).sum()}, {xi}, {}, true, true)[0];
  Derivatives d;
  if (create_graph) {
    // Rows stay in the graph: stack them.
    std::vector<at::Tensor> rows;
    rows.reserve(static_cast<std::size_t>(D));
    for (std::int64_t i = 0; i < D; ++i)
      rows.push_back(torch::autograd::grad({g.select(1, i).sum()}, {xi}, {}, true, true)[0]);
    d.hessian = at::stack(rows, 1);
    d.gradient = g;
    return d;
  }
  d.hessian = at::empty({B, D, D}, x.options());
  // One backward per input dimension, seeded with the basis vector e_i for every sample: the
  // seed is one reused buffer with a moving column of ones (no select/sum nodes per row).
  auto seed = at::zeros({B, D}, x.options());
  for (std::int64_t i = 0; i < D; ++i) {
    auto column = seed.select(1, i);
    column.fill_(1);
    auto row = torch::autograd::grad({g}, {xi}, {seed}, /*retain_graph=*/true)[0];
    d.hessian.select(1, i).copy_(row);
    column.zero_();
  }
  d.gradient = g.detach();
  return d;
}

Derivatives hessian_sparse(const ScalarFunction& f, const at::Tensor& x, const at::Tensor& pattern, std::int64_t* colours) {
  const std::int64_t B = x.size(0), D = x.size(1);
  if (pattern.dim() != 2 || pattern.size(0) != D || pattern.size(1) != D)
    throw std::invalid_argument("hessian_sparse: the pattern must be [D, D] for inputs of D = " + std::to_string(D));
  const at::Tensor p = pattern.to(at::kCPU).to(at::kBool).contiguous();
  if (!p.equal(p.t())) throw std::invalid_argument("hessian_sparse: a Hessian's pattern is symmetric");
  const bool* P = p.data_ptr<bool>();
  // Greedy colouring: column j joins the first colour none of whose columns has a nonzero in a
  // row where j has one; owner[c][i] is then the one column of colour c nonzero in row i.
  std::vector<std::vector<std::int64_t>> owner;
  for (std::int64_t j = 0; j < D; ++j) {
    std::size_t c = 0;
    for (; c < owner.size(); ++c) {
      bool clash = false;
      for (std::int64_t i = 0; i < D && !clash; ++i) clash = P[i * D + j] && owner[c][i] >= 0;
      if (!clash) break;
    }
    if (c == owner.size()) owner.emplace_back(D, -1);
    for (std::int64_t i = 0; i < D; ++i)
      if (P[i * D + j]) owner[c][i] = j;
  }
  if (colours) *colours = static_cast<std::int64_t>(owner.size());

  at::AutoGradMode grad_mode(true);
  auto xi = x.detach().requires_grad_(true);
  auto g = torch::autograd::grad({f(xi).sum()}, {xi}, {}, true, true)[0];
  Derivatives d{g.detach(), at::zeros({B, D * D}, x.options())};  // the dense result, written once
  for (std::size_t c = 0; c < owner.size(); ++c) {
    std::vector<std::int64_t> rows, flat;
    std::vector<double> seed(static_cast<std::size_t>(D), 0.0);  // Σ of the colour's basis vectors
    for (std::int64_t i = 0; i < D; ++i)
      if (owner[c][i] >= 0) {
        rows.push_back(i);
        flat.push_back(i * D + owner[c][i]);
        seed[static_cast<std::size_t>(owner[c][i])] = 1;
      }
    const at::Tensor v = at::tensor(seed, at::kDouble).to(x.options()).expand({B, D});
    const at::Tensor hv = torch::autograd::grad({g}, {xi}, {v}, /*retain_graph=*/c + 1 < owner.size())[0];
    const at::Tensor r = at::tensor(rows, at::kLong).to(x.device()), at_flat = at::tensor(flat, at::kLong).to(x.device());
    d.hessian.index_copy_(1, at_flat, hv.index_select(1, r));
  }
  d.hessian = d.hessian.view({B, D, D});
  return d;
}

Derivatives hessian_closed_form(const JetFunction& f, const at::Tensor& x) {
  const Jet y = f(Jet::variable(x));
  return {y.jacobian.select(1, 0), y.hessian_or_zeros().select(1, 0)};
}

Jet jet_by_autograd(const VectorFunction& f, const Jet& x) {
  // f(x(z)) by the chain rule, with f's own derivatives in x from autograd:
  //   J_f = G J_x,   H_f = Σ_d G_d H_x[d] + J_xᵀ (∂²f/∂x²) J_x.
  at::AutoGradMode grad_mode(true);
  const at::Tensor xin = x.value.requires_grad() ? x.value : x.value.detach().requires_grad_(true);
  const at::Tensor u = f(xin);
  const std::int64_t B = u.size(0), U = u.size(1), D = xin.size(1);
  std::vector<at::Tensor> gradients, hessians;
  for (std::int64_t k = 0; k < U; ++k) {
    at::Tensor g = u.requires_grad() ? torch::autograd::grad({u.select(1, k).sum()}, {xin}, {}, true, true, true)[0] : at::Tensor();
    if (!g.defined()) g = at::zeros_like(xin);
    std::vector<at::Tensor> rows;
    for (std::int64_t d = 0; d < D; ++d) {
      auto r = g.requires_grad() ? torch::autograd::grad({g.select(1, d).sum()}, {xin}, {}, true, true, true)[0] : at::Tensor();
      rows.push_back(r.defined() ? r : at::zeros_like(xin));
    }
    gradients.push_back(g);
    hessians.push_back(at::stack(rows, 1));
  }
  const at::Tensor G = at::stack(gradients, 1);  // [B, U, D]
  const at::Tensor Hu = at::stack(hessians, 1);  // [B, U, D, D]
  Jet y;
  y.value = u;
  y.jacobian = batched_matmul(G, x.jacobian);  // [B, U, K]
  const std::int64_t K = x.inputs();
  // J_xᵀ Hu J_x per output: [B, U, K, K].
  const auto Jx = x.jacobian.unsqueeze(1);  // [B, 1, D, K]
  y.hessian = batched_matmul(batched_matmul(Jx.transpose(2, 3), Hu), Jx);
  if (x.hessian.defined()) y.hessian = y.hessian + batched_matmul(G, x.hessian.reshape({B, D, K * K})).reshape({B, U, K, K});
  return y;
}

}  // namespace athletes
