#include "athletes/nn/host_mlp_hessian.hpp"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <cmath>
#include <stdexcept>

#include "athletes/nn/host_layer_kernels.hpp"

namespace athletes {
namespace {

using namespace elementwise;

// Rows are stacked slot-major, [1 + K, B, width]: slot 0 the values (forward) or the adjoints
// (reverse), slot 1 + k their tangents in direction k. A layer is one product over all of them.
//
// Forward, per hidden layer: a = W h + b, ȧ_k = W ḣ_k; h' = σ(a), ḣ'_k = σ'(a) ȧ_k.
// Reverse, from an output's adjoint δ_L = ∂φ_u/∂o and its tangents δ̇_L,k = ∇²φ_u ȯ_k:
//   g = Wᵀ δ, ġ_k = Wᵀ δ̇_k (W is constant), then through the activation below
//   δ = σ' g, δ̇_k = σ' ġ_k + σ'' ȧ_k g.
// At the input, g = ∂y_u/∂s and ġ_k = ∇²_s y_u J_s e_k, so
//   J_y = gᵀ J_s,   H_y = J_sᵀ ∇²_s y_u J_s + Σ_d g_d H_s[d] = (ġ)ᵀ J_s + Σ_d g_d H_s[d].
struct Forward {
  std::vector<at::Tensor> pre;     // per hidden layer [1 + K, B, H]: the pre-activation's tangents (slots 1..K)
  std::vector<at::Tensor> d1, d2;  // per hidden layer σ', σ'' [B, H]
  at::Tensor output;               // [1 + K, B, A]: o and its tangents
};

template <class T>
Forward forward(const at::Tensor& stacked, const MlpJetLayers& net) {
  Forward f;
  const std::int64_t S = stacked.size(0), B = stacked.size(1), rows = S * B;
  const std::size_t L = net.weights.size();
  at::Tensor x = stacked;
  for (std::size_t l = 0; l < L; ++l) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t out = W.size(0), in = W.size(1);
    at::Tensor z = at::empty({S, B, out}, x.options());
    row_major_gemm<T>(false, true, rows, out, in, x.data_ptr<T>(), W.data_ptr<T>(), false, z.data_ptr<T>());
    if (l + 1 == L) {  // no activation after the last layer
      z.select(0, 0).add_(net.biases[l]);
      f.output = z;
      return f;
    }
    const std::int64_t n = B * out;
    at::Tensor a = at::empty_like(z), d1 = at::empty({B, out}, x.options()), d2 = at::empty_like(d1), d3 = at::empty_like(d1);
    T* A = a.data_ptr<T>();
    const T* Z = z.data_ptr<T>();
    std::copy(Z, Z + n, A);
    activation_derivatives<T>(net.activation, net.negative_slope, net.biases[l].data_ptr<T>(), B, out, true, A, d1.data_ptr<T>(),
                              d2.data_ptr<T>(), d3.data_ptr<T>());
    for (std::int64_t k = 1; k < S; ++k) multiply(n, d1.data_ptr<T>(), Z + k * n, A + k * n);
    f.pre.push_back(z);
    f.d1.push_back(d1);
    f.d2.push_back(d2);
    x = a;
  }
  throw std::logic_error("host_mlp_hessian: a network without layers");
}

// The adjoint slots at the input from an output's adjoint slots G [1 + K, B, A].
template <class T>
at::Tensor reverse(at::Tensor G, const MlpJetLayers& net, const Forward& f) {
  const std::int64_t S = G.size(0), B = G.size(1), rows = S * B;
  for (std::size_t l = net.weights.size(); l-- > 0;) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t out = W.size(0), in = W.size(1);
    at::Tensor g = at::empty({S, B, in}, G.options());
    row_major_gemm<T>(false, false, rows, in, out, G.data_ptr<T>(), W.data_ptr<T>(), false, g.data_ptr<T>());
    if (l == 0) return g;
    const std::int64_t n = B * in;
    const T *g1 = f.d1[l - 1].data_ptr<T>(), *g2 = f.d2[l - 1].data_ptr<T>(), *tangents = f.pre[l - 1].data_ptr<T>(),
            *adjoint = g.data_ptr<T>();
    at::Tensor delta = at::empty_like(g);
    T* D = delta.data_ptr<T>();
    multiply(n, g1, adjoint, D);
    for (std::int64_t k = 1; k < S; ++k) product_plus_triple(n, g1, adjoint + k * n, g2, tangents + k * n, adjoint, D + k * n);
    G = delta;
  }
  throw std::logic_error("host_mlp_hessian: a network without layers");
}

// φ_u at one row's o [A]: its value, gradient [A] and Hessian [A, A].
template <class T>
T output_map(const MlpOutputMap& map, const T* o, std::int64_t A, std::int64_t u, T* grad, T* hess) {
  std::fill(hess, hess + A * A, T(0));
  if (map.kind == MlpOutputMap::Kind::clamp) {
    const T low = static_cast<T>(map.low[u]), high = static_cast<T>(map.high[u]);
    std::fill(grad, grad + A, T(0));
    grad[u] = o[u] > low && o[u] < high ? T(1) : T(0);
    return std::max(std::min(o[u], high), low);
  }
  // p = softmax(o), y = Σ f_a p_a: ∂y/∂o_a = p_a (f_a − y), ∂²y/∂o_a∂o_b = δ_ab g_a − p_b g_a − p_a g_b.
  T top = o[0];
  for (std::int64_t a = 1; a < A; ++a) top = std::max(top, o[a]);
  T total = 0, y = 0;
  for (std::int64_t a = 0; a < A; ++a) total += (grad[a] = std::exp(o[a] - top));
  for (std::int64_t a = 0; a < A; ++a) y += static_cast<T>(map.forces[a]) * (grad[a] /= total);
  std::vector<T> p(grad, grad + A);
  for (std::int64_t a = 0; a < A; ++a) grad[a] = p[a] * (static_cast<T>(map.forces[a]) - y);
  for (std::int64_t a = 0; a < A; ++a)
    for (std::int64_t b = 0; b < A; ++b) hess[a * A + b] = (a == b ? grad[a] : T(0)) - p[b] * grad[a] - p[a] * grad[b];
  return y;
}

template <class T>
Jet hessian_jet(const Jet& input, const MlpJetLayers& net, const MlpOutputMap& map) {
  const std::int64_t B = input.value.size(0), I = input.width(), K = input.inputs(), S = 1 + K;
  const at::Tensor J = input.jacobian.contiguous();
  const Forward f = forward<T>(at::cat({input.value.unsqueeze(0), J.permute({2, 0, 1})}, 0).contiguous(), net);
  const std::int64_t A = f.output.size(2), U = map.kind == MlpOutputMap::Kind::clamp ? A : 1, slot = B * A;
  const auto options = input.value.options();
  Jet y{at::empty({B, U}, options), at::empty({B, U, K}, options), at::empty({B, U, K, K}, options)};
  at::Tensor seeds = at::empty({S, B, A}, options);
  const T* O = f.output.data_ptr<T>();
  T* value = y.value.data_ptr<T>();
  std::vector<T> grad(static_cast<std::size_t>(A)), hess(static_cast<std::size_t>(A * A));
  for (std::int64_t u = 0; u < U; ++u) {
    T* G = seeds.data_ptr<T>();
    for (std::int64_t b = 0; b < B; ++b) {
      value[b * U + u] = output_map<T>(map, O + b * A, A, u, grad.data(), hess.data());
      for (std::int64_t a = 0; a < A; ++a) G[b * A + a] = grad[a];
      for (std::int64_t k = 1; k < S; ++k)
        for (std::int64_t a = 0; a < A; ++a) {
          T s = 0;
          for (std::int64_t c = 0; c < A; ++c) s += hess[a * A + c] * O[k * slot + b * A + c];
          G[k * slot + b * A + a] = s;
        }
    }
    const at::Tensor g = reverse<T>(seeds, net, f);
    const at::Tensor g0 = g.select(0, 0).unsqueeze(1);  // [B, 1, I]
    y.jacobian.select(1, u).copy_(at::bmm(g0, J).squeeze(1));
    at::Tensor h = at::bmm(g.narrow(0, 1, K).permute({1, 0, 2}), J);  // [B, K, K]
    if (input.hessian.defined()) h += at::bmm(g0, input.hessian.reshape({B, I, K * K})).view({B, K, K});
    y.hessian.select(1, u).copy_(h);
  }
  return y;
}

}  // namespace

bool host_mlp_hessian_serves(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map) {
  if (at::GradMode::is_enabled() || !host_mlp_jet_serves(input, layers)) return false;
  const auto dtype = input.value.scalar_type();
  if (input.jacobian.scalar_type() != dtype || !input.jacobian.device().is_cpu()) return false;
  if (input.hessian.defined() && (input.hessian.scalar_type() != dtype || !input.hessian.device().is_cpu())) return false;
  const auto A = static_cast<std::size_t>(layers.weights.back().size(0));
  if (map.kind == MlpOutputMap::Kind::clamp) return map.low.size() == A && map.high.size() == A;
  return map.forces.size() == A;
}

Jet host_mlp_hessian(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map) {
  if (!host_mlp_hessian_serves(input, layers, map))
    throw std::invalid_argument("host_mlp_hessian: inputs it does not serve (host_mlp_hessian_serves)");
  return input.value.scalar_type() == at::kDouble ? hessian_jet<double>(input, layers, map) : hessian_jet<float>(input, layers, map);
}

}  // namespace athletes
