#include "athletes/numerics/jet.hpp"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "athletes/numerics/batched_matmul.hpp"
#include "athletes/numerics/host_jet.hpp"

namespace athletes {
namespace {

at::Tensor outer_product(const at::Tensor& a, const at::Tensor& b) { return a.unsqueeze(3) * b.unsqueeze(2); }

// Sum of the terms that are defined (undefined = zero).
at::Tensor add_defined(const at::Tensor& a, const at::Tensor& b) {
  if (!a.defined()) return b;
  if (!b.defined()) return a;
  return a + b;
}

// v' = g(v) with first and second derivatives g1, g2 (g2 undefined: zero).
Jet pointwise(const Jet& x, const at::Tensor& g, const at::Tensor& g1, const at::Tensor& g2) {
  Jet y;
  y.value = g;
  y.jacobian = g1.unsqueeze(2) * x.jacobian;
  at::Tensor h;
  if (x.hessian.defined()) h = g1.unsqueeze(2).unsqueeze(3) * x.hessian;
  if (g2.defined()) h = add_defined(h, g2.unsqueeze(2).unsqueeze(3) * outer_product(x.jacobian, x.jacobian));
  y.hessian = h;
  return y;
}

at::Tensor index_tensor(const std::vector<std::int64_t>& index, const at::Tensor& like) {
  return at::tensor(index, at::TensorOptions().dtype(at::kLong)).to(like.device());
}

}  // namespace

Jet Jet::variable(const at::Tensor& x) {
  const std::int64_t B = x.size(0), D = x.size(1);
  return {x, at::eye(D, x.options()).expand({B, D, D}), at::Tensor()};
}

Jet Jet::constant(const at::Tensor& v, std::int64_t inputs) {
  return {v, at::zeros({v.size(0), v.size(1), inputs}, v.options()), at::Tensor()};
}

Jet Jet::to(at::ScalarType dtype) const {
  return {value.to(dtype), jacobian.to(dtype), hessian.defined() ? hessian.to(dtype) : at::Tensor()};
}

bool Jet::needs_graph() const {
  if (!at::GradMode::is_enabled()) return false;
  return value.requires_grad() || jacobian.requires_grad() || (hessian.defined() && hessian.requires_grad());
}

bool Jet::on_host_float() const {
  auto host_float = [](const at::Tensor& t) { return t.is_cpu() && t.scalar_type() == at::kFloat; };
  return host_float(value) && host_float(jacobian) && (!hessian.defined() || host_float(hessian));
}

HostJet to_host(const Jet& x) {
  if (!x.on_host_float()) throw std::invalid_argument("to_host: a jet that is not float32 in host memory");
  const std::int64_t B = x.value.size(0), W = x.width(), D = x.inputs();
  HostJet h(B, W, D);
  auto copy = [](const at::Tensor& t, std::vector<float>& to) {
    const at::Tensor c = t.contiguous();
    std::copy(c.data_ptr<float>(), c.data_ptr<float>() + c.numel(), to.begin());
  };
  copy(x.value, h.value);
  copy(x.jacobian, h.jacobian);
  if (x.hessian.defined()) copy(x.hessian, h.hessian);  // else the zeros HostJet starts with
  return h;
}

Jet from_host(const HostJet& x) {
  const auto f32 = at::TensorOptions().dtype(at::kFloat);
  Jet j{at::empty({x.rows, x.width}, f32), at::empty({x.rows, x.width, x.inputs}, f32),
        at::empty({x.rows, x.width, x.inputs, x.inputs}, f32)};
  std::copy(x.value.begin(), x.value.end(), j.value.data_ptr<float>());
  std::copy(x.jacobian.begin(), x.jacobian.end(), j.jacobian.data_ptr<float>());
  std::copy(x.hessian.begin(), x.hessian.end(), j.hessian.data_ptr<float>());
  return j;
}

at::Tensor Jet::hessian_or_zeros() const {
  if (hessian.defined()) return hessian;
  const auto D = inputs();
  return at::zeros({value.size(0), value.size(1), D, D}, value.options());
}

namespace ops {

at::Tensor linear(const at::Tensor& x, const at::Tensor& W, const at::Tensor& b) {
  return b.defined() ? at::addmm(b, x, W.t()) : at::mm(x, W.t());
}

Jet linear(const Jet& x, const at::Tensor& W, const at::Tensor& b) {
  Jet y;
  y.value = linear(x.value, W, b);
  y.jacobian = batched_matmul(W, x.jacobian);  // [O, H] @ [B, H, D]
  if (x.hessian.defined()) {
    const auto B = x.value.size(0), H = x.value.size(1), D = x.inputs();
    y.hessian = batched_matmul(W, x.hessian.reshape({B, H, D * D})).reshape({B, W.size(0), D, D});
  }
  return y;
}

at::Tensor affine(const at::Tensor& x, const at::Tensor& s, const at::Tensor& shift) {
  return shift.defined() ? at::addcmul(shift, x, s) : x * s;
}

Jet affine(const Jet& x, const at::Tensor& s, const at::Tensor& shift) {
  Jet y;
  y.value = affine(x.value, s, shift);
  y.jacobian = x.jacobian * s.unsqueeze(-1);
  if (x.hessian.defined()) y.hessian = x.hessian * s.unsqueeze(-1).unsqueeze(-1);
  return y;
}

at::Tensor scale(const at::Tensor& x, double c) { return x * c; }
Jet scale(const Jet& x, double c) {
  return {x.value * c, x.jacobian * c, x.hessian.defined() ? x.hessian * c : at::Tensor()};
}

at::Tensor add_constant(const at::Tensor& x, double c) { return x + c; }
Jet add_constant(const Jet& x, double c) { return {x.value + c, x.jacobian, x.hessian}; }

at::Tensor tanh(const at::Tensor& x) { return at::tanh(x); }
Jet tanh(const Jet& x) {
  auto t = at::tanh(x.value);
  auto d = 1 - t * t;
  return pointwise(x, t, d, -2 * t * d);
}

at::Tensor softplus(const at::Tensor& x) { return at::softplus(x); }
Jet softplus(const Jet& x) {
  auto s = at::sigmoid(x.value);
  return pointwise(x, at::softplus(x.value), s, s * (1 - s));
}

at::Tensor sigmoid(const at::Tensor& x) { return at::sigmoid(x); }
Jet sigmoid(const Jet& x) {
  auto s = at::sigmoid(x.value);
  auto d = s * (1 - s);
  return pointwise(x, s, d, d * (1 - 2 * s));
}

at::Tensor sin(const at::Tensor& x) { return at::sin(x); }
Jet sin(const Jet& x) {
  auto s = at::sin(x.value);
  return pointwise(x, s, at::cos(x.value), -s);
}

at::Tensor cos(const at::Tensor& x) { return at::cos(x); }
Jet cos(const Jet& x) {
  auto c = at::cos(x.value);
  return pointwise(x, c, -at::sin(x.value), -c);
}

at::Tensor relu(const at::Tensor& x) { return at::relu(x); }
Jet relu(const Jet& x) { return pointwise(x, at::relu(x.value), (x.value > 0).to(x.value.scalar_type()), at::Tensor()); }

at::Tensor leaky_relu(const at::Tensor& x, double slope) { return at::leaky_relu(x, slope); }
Jet leaky_relu(const Jet& x, double slope) {
  auto d = at::where(x.value > 0, at::ones_like(x.value), at::full_like(x.value, slope));
  return pointwise(x, at::leaky_relu(x.value, slope), d, at::Tensor());
}

at::Tensor elu(const at::Tensor& x) { return at::elu(x); }
Jet elu(const Jet& x) {
  auto e = at::exp(at::clamp_max(x.value, 0));
  auto pos = x.value > 0;
  return pointwise(x, at::elu(x.value), at::where(pos, at::ones_like(e), e), at::where(pos, at::zeros_like(e), e));
}

at::Tensor square(const at::Tensor& x) { return x * x; }
Jet square(const Jet& x) { return pointwise(x, x.value * x.value, 2 * x.value, at::full_like(x.value, 2.0)); }

at::Tensor rsqrt(const at::Tensor& x) { return at::rsqrt(x); }
Jet rsqrt(const Jet& x) {
  auto r = at::rsqrt(x.value);
  auto r3 = r * r * r;
  return pointwise(x, r, -0.5 * r3, 0.75 * r3 * r * r);
}

at::Tensor wrap_angle(const at::Tensor& x) { return at::remainder(x + M_PI, 2 * M_PI) - M_PI; }
Jet wrap_angle(const Jet& x) { return {wrap_angle(x.value), x.jacobian, x.hessian}; }

at::Tensor mul(const at::Tensor& a, const at::Tensor& b) { return a * b; }
Jet mul(const Jet& a, const Jet& b) {
  Jet y;
  y.value = a.value * b.value;
  const auto av = a.value.unsqueeze(2), bv = b.value.unsqueeze(2);
  y.jacobian = av * b.jacobian + bv * a.jacobian;
  at::Tensor h = outer_product(a.jacobian, b.jacobian);
  h = h + h.transpose(2, 3);
  if (b.hessian.defined()) h = h + av.unsqueeze(3) * b.hessian;
  if (a.hessian.defined()) h = h + bv.unsqueeze(3) * a.hessian;
  y.hessian = h;
  return y;
}

at::Tensor add(const at::Tensor& a, const at::Tensor& b) { return a + b; }
Jet add(const Jet& a, const Jet& b) {
  return {a.value + b.value, a.jacobian + b.jacobian, add_defined(a.hessian, b.hessian)};
}

at::Tensor sub(const at::Tensor& a, const at::Tensor& b) { return a - b; }
Jet sub(const Jet& a, const Jet& b) {
  at::Tensor h = a.hessian;
  if (b.hessian.defined()) h = h.defined() ? h - b.hessian : -b.hessian;
  return {a.value - b.value, a.jacobian - b.jacobian, h};
}

at::Tensor sum_features(const at::Tensor& x) { return x.sum(1, true); }
Jet sum_features(const Jet& x) {
  return {x.value.sum(1, true), x.jacobian.sum(1, true), x.hessian.defined() ? x.hessian.sum(1, true) : at::Tensor()};
}

at::Tensor mean_features(const at::Tensor& x) { return x.mean(1, true); }
Jet mean_features(const Jet& x) {
  return {x.value.mean(1, true), x.jacobian.mean(1, true), x.hessian.defined() ? x.hessian.mean(1, true) : at::Tensor()};
}

at::Tensor cat(const std::vector<at::Tensor>& xs) { return at::cat(xs, 1); }
Jet cat(const std::vector<Jet>& xs) {
  if (xs.empty()) throw std::invalid_argument("cat of no jets");
  std::vector<at::Tensor> v, j, h;
  bool any_hessian = false;
  for (const auto& x : xs) any_hessian = any_hessian || x.hessian.defined();
  for (const auto& x : xs) {
    v.push_back(x.value);
    j.push_back(x.jacobian);
    if (any_hessian) h.push_back(x.hessian_or_zeros());
  }
  return {at::cat(v, 1), at::cat(j, 1), any_hessian ? at::cat(h, 1) : at::Tensor()};
}

at::Tensor columns(const at::Tensor& x, const std::vector<std::int64_t>& index) {
  return x.index_select(1, index_tensor(index, x));
}
Jet columns(const Jet& x, const std::vector<std::int64_t>& index) {
  const auto i = index_tensor(index, x.value);
  return {x.value.index_select(1, i), x.jacobian.index_select(1, i),
          x.hessian.defined() ? x.hessian.index_select(1, i) : at::Tensor()};
}

at::Tensor layer_norm(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta, double eps) {
  return at::layer_norm(x, {x.size(1)}, gamma, beta, eps);
}

Jet layer_norm(const Jet& x, const at::Tensor& gamma, const at::Tensor& beta, double eps) {
  // The same formula as the tensor path, (x − μ) / sqrt(var + ε) · γ + β, composed of jet ops.
  const Jet centred = sub(x, mean_features(x));
  const Jet inv_std = rsqrt(add_constant(mean_features(square(centred)), eps));
  return affine(mul(centred, inv_std), gamma, beta);
}

at::Tensor mask(const at::Tensor& x, const at::Tensor& m) { return x * m; }
Jet mask(const Jet& x, const at::Tensor& m) { return affine(x, m, at::Tensor()); }

at::Tensor clamp(const at::Tensor& x, const at::Tensor& low, const at::Tensor& high) { return at::max(at::min(x, high), low); }
Jet clamp(const Jet& x, const at::Tensor& low, const at::Tensor& high) {
  const at::Tensor inside = at::logical_and(x.value > low, x.value < high).to(x.value.scalar_type());
  return {clamp(x.value, low, high), x.jacobian * inside.unsqueeze(2),
          x.hessian.defined() ? x.hessian * inside.unsqueeze(2).unsqueeze(3) : at::Tensor()};
}

}  // namespace ops
}  // namespace athletes
