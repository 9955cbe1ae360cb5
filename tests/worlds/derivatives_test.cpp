// The derivatives module: the per-sample loop, batched autograd and closed-form jets agree with
// each other to rounding and with central finite differences, in float64, for an MLP and for the
// block architecture (LayerNorm, squeeze-and-excitation, residual).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/numerics/jet.hpp"
#include "athletes/optim/flat_adamw.hpp"
#include "worlds/common/networks.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/mlp_lagrangian.hpp"

using namespace athletes;

namespace {

double max_rel(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-12)).item<double>();
}

struct Nets {
  ParameterTree owner{"test"};
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(7);
  Mlp mlp;
  BlockStack blocks;
  Nets() {
    mlp = Mlp(owner, "mlp", 5, {16, 12}, 1, Activation::tanh, gen);
    blocks = BlockStack(owner, "blocks", 5, {8, 8}, 1, 2, 0.0, gen);
    owner.to(at::kDouble);
    torch::NoGradGuard no_grad;
    for (auto& p : owner.parameters()) p.add_(0.3 * at::randn(p.sizes(), gen, at::kDouble));  // LayerNorm γ, β off 1, 0
  }
  // A scalar with cross terms: a softplus MLP's output times a product of inputs.
  template <class V>
  V mlp_f(const V& x) const {
    V y = mlp(x);
    return ops::add(ops::mul(y, ops::sin(ops::columns(x, {0}))), ops::mul(ops::columns(x, {1}), ops::columns(x, {2})));
  }
  template <class V>
  V block_f(const V& x) const {
    return blocks(x, ForwardMode{});
  }
};

at::Tensor central_gradient(const ScalarFunction& f, const at::Tensor& x, double h) {
  auto g = at::zeros_like(x);
  for (std::int64_t d = 0; d < x.size(1); ++d) {
    auto e = at::zeros_like(x);
    e.select(1, d).fill_(h);
    g.select(1, d).copy_((f(x + e) - f(x - e)) / (2 * h));
  }
  return g;
}

void check_function(const ScalarFunction& f, const JetFunction& jf, const at::Tensor& x) {
  torch::NoGradGuard no_grad;
  const Derivatives loop = hessian_loop(f, x);
  const Derivatives batched = hessian_autograd(f, x);
  const Derivatives closed = hessian_closed_form(jf, x);
  CHECK(max_rel(batched.gradient, loop.gradient) <= 1e-11);
  CHECK(max_rel(batched.hessian, loop.hessian) <= 1e-11);
  CHECK(max_rel(closed.gradient, loop.gradient) <= 1e-11);
  CHECK(max_rel(closed.hessian, loop.hessian) <= 1e-11);
  CHECK(max_rel(jacobian_autograd(f, x), loop.gradient) <= 1e-11);
  CHECK(max_rel(jacobian_loop(f, x), loop.gradient) <= 1e-11);
  // Finite differences: of f for the gradient, of the gradient for the Hessian.
  const double h = 1e-5;
  CHECK(max_rel(central_gradient(f, x, h), closed.gradient) <= 1e-6);
  auto fd_hessian = at::zeros_like(closed.hessian);
  for (std::int64_t i = 0; i < x.size(1); ++i) {
    auto gi = [&](const at::Tensor& z) { return jacobian_autograd(f, z).select(1, i); };
    fd_hessian.select(1, i).copy_(central_gradient(gi, x, h));
  }
  CHECK(max_rel(fd_hessian, closed.hessian) <= 1e-4);
  // The Hessian of a scalar is symmetric.
  CHECK(max_rel(closed.hessian.transpose(1, 2), closed.hessian) <= 1e-12);
}

}  // namespace

TEST_CASE("derivative paths agree with each other and with finite differences (MLP)", "[derivatives]") {
  Nets nets;
  auto x = at::randn({6, 5}, at::kDouble);
  check_function([&](const at::Tensor& z) { return nets.mlp_f(z).squeeze(1); }, [&](const Jet& z) { return nets.mlp_f(z); }, x);
}

TEST_CASE("derivative paths agree through LayerNorm, squeeze-and-excitation and residual blocks", "[derivatives]") {
  Nets nets;
  auto x = at::randn({6, 5}, at::kDouble);
  check_function([&](const at::Tensor& z) { return nets.block_f(z).squeeze(1); }, [&](const Jet& z) { return nets.block_f(z); },
                 x);
}

TEST_CASE("a Hessian through the closed form trains: its parameter gradient matches double backward", "[derivatives]") {
  Nets nets;
  auto x = at::randn({4, 5}, at::kDouble);
  auto loss_of = [&](bool closed) {
    for (auto& p : nets.owner.parameters()) p.mutable_grad().reset();
    at::Tensor H = closed ? hessian_closed_form([&](const Jet& z) { return nets.mlp_f(z); }, x).hessian
                          : hessian_autograd([&](const at::Tensor& z) { return nets.mlp_f(z).squeeze(1); }, x, true).hessian;
    H.pow(2).sum().backward();
    std::vector<at::Tensor> g;
    for (auto& p : nets.owner.parameters())
      if (p.grad().defined()) g.push_back(p.grad().reshape({-1}).clone());
    return at::cat(g);
  };
  auto closed = loss_of(true), autograd = loss_of(false);
  CHECK(max_rel(closed, autograd) <= 1e-10);
}

TEST_CASE("the Table 4.1 function's batched Hessian is exact", "[derivatives]") {
  auto f = [](const at::Tensor& x) { return (2 * x.pow(3) - x.pow(2)).sum(1); };
  auto x = at::randn({16, 40}, at::kDouble);
  auto d = hessian_autograd(f, x);
  CHECK(max_rel(d.hessian, at::diag_embed(12 * x - 2)) <= 1e-14);
  CHECK(max_rel(d.gradient, 6 * x * x - 2 * x) <= 1e-14);
}

TEST_CASE("a Hessian from its sparsity pattern equals the dense one in one product per colour", "[derivatives]") {
  auto x = at::randn({8, 30}, at::kDouble);
  const std::int64_t D = x.size(1);
  std::int64_t colours = 0;
  // Separable (Table 4.1's function): the identity pattern, one colour.
  auto separable = [](const at::Tensor& z) { return (2 * z.pow(3) - z.pow(2)).sum(1); };
  auto d = hessian_sparse(separable, x, at::eye(D, at::kBool), &colours);
  CHECK(colours == 1);
  CHECK(max_rel(d.hessian, at::diag_embed(12 * x - 2)) <= 1e-14);
  CHECK(max_rel(d.gradient, 6 * x * x - 2 * x) <= 1e-14);
  // A chain Σ sin(x_i x_{i+1}) + x_i³: tridiagonal, three colours, equal to the dense autograd Hessian.
  auto chain = [](const at::Tensor& z) {
    const auto n = z.size(1);
    return (z.narrow(1, 0, n - 1) * z.narrow(1, 1, n - 1)).sin().sum(1) + z.pow(3).sum(1);
  };
  const at::Tensor band = (at::arange(D).unsqueeze(1) - at::arange(D).unsqueeze(0)).abs() <= 1;
  auto banded = hessian_sparse(chain, x, band, &colours);
  CHECK(colours == 3);
  auto dense = hessian_autograd(chain, x);
  CHECK(max_rel(banded.hessian, dense.hessian) <= 1e-13);
  CHECK(max_rel(banded.gradient, dense.gradient) <= 1e-14);
  // The full pattern is the dense method: D colours.
  hessian_sparse(chain, x, at::ones({D, D}, at::kBool), &colours);
  CHECK(colours == D);
  // A pattern that is not symmetric, or of the wrong size, is refused.
  CHECK_THROWS_WITH(hessian_sparse(chain, x, at::triu(at::ones({D, D}, at::kBool))), Catch::Contains("symmetric"));
  CHECK_THROWS_WITH(hessian_sparse(chain, x, at::eye(D + 1, at::kBool)), Catch::Contains("[D, D]"));
}

TEST_CASE("FlatAdamW refuses a non-finite gradient and leaves the parameters as they were", "[derivatives][optimizer]") {
  auto p = torch::ones({3}, torch::requires_grad());
  FlatAdamW opt({p}, 0.1, 0.0);
  (p * std::numeric_limits<double>::quiet_NaN()).sum().backward();
  double norm = 0;
  CHECK_FALSE(opt.step_if_finite(1.0, &norm));
  CHECK_FALSE(std::isfinite(norm));
  CHECK(p.detach().eq(1).all().item<bool>());
}

TEST_CASE("the contracted closed form of an MLP scalar equals autograd, inputs with curvature included", "[derivatives]") {
  Nets nets;
  auto x = at::randn({6, 5}, at::kDouble);
  const Derivatives closed = mlp_scalar_derivatives(nets.mlp, nets.mlp.layers.back(), ops::sin(Jet::variable(x)));
  const Derivatives reference = hessian_autograd([&](const at::Tensor& z) { return nets.mlp(at::sin(z)).squeeze(1); }, x);
  CHECK(max_rel(closed.gradient, reference.gradient) <= 1e-11);
  CHECK(max_rel(closed.hessian, reference.hessian) <= 1e-11);
}

TEST_CASE("the MLP scalar in N + 1 directions gives the Euler-Lagrange terms of the full Hessian", "[derivatives][lagrangian]") {
  Nets nets;  // 5 inputs: take the first 4 as x = (q, q̇) with N = 2 and a constant fifth
  const std::int64_t N = 2;
  auto x = at::randn({7, 2 * N}, at::kDouble);
  auto features = [&](const Jet& X) { return ops::cat({ops::sin(X), Jet::constant(at::ones({7, 1}, at::kDouble), 2 * N)}); };
  const Jet z = features(Jet::variable(x));
  const LagrangianTerms full = lagrangian_terms(mlp_scalar_derivatives(nets.mlp, nets.mlp.layers.back(), z), N);
  const LagrangianTerms directional =
      lagrangian_terms_directional(mlp_scalar_directional(nets.mlp, nets.mlp.layers.back(), z, euler_lagrange_directions(x)), N);
  const at::Tensor qdot = x.narrow(1, N, N);
  CHECK(max_rel(directional.grad_q, full.grad_q) <= 1e-12);
  CHECK(max_rel(directional.mass, full.mass) <= 1e-12);
  CHECK(max_rel(directional.coupling_velocity, at::matmul(full.coupling, qdot.unsqueeze(2)).squeeze(2)) <= 1e-12);
  CHECK(max_rel(euler_lagrange_accelerations(directional, qdot, {}, 1e-3), euler_lagrange_accelerations(full, qdot, {}, 1e-3)) <= 1e-10);
}
