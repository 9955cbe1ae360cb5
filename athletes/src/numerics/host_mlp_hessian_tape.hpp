#pragma once
// What host_mlp_hessian.cpp (the evaluation) and host_mlp_hessian_backward.cpp (its reverse)
// share: the tape and the output map's derivatives. Internal to those two files.
//
// Rows are stacked slot-major, [1 + K, B, width]: slot 0 the values (forward) or the adjoints
// (reverse), slot 1 + k their tangents in direction k. A layer is one product over all of them.
//
// Forward, per hidden layer: z = W x + b, ż_k = W ẋ_k; x' = σ(z), ẋ'_k = σ'(z) ż_k.
// Reverse, from an output's adjoint δ_L = ∂φ_u/∂o and its tangents δ̇_L,k = ∇²φ_u ȯ_k:
//   g = Wᵀ δ, ġ_k = Wᵀ δ̇_k (W is constant), then through the activation below
//   δ = σ' g, δ̇_k = σ' ġ_k + σ'' ż_k g.
// At the input, g = ∂y_u/∂s and ġ_k = ∇²_s y_u J_s e_k, so
//   J_y = gᵀ J_s,   H_y = J_sᵀ ∇²_s y_u J_s + Σ_d g_d H_s[d] = (ġ)ᵀ J_s + Σ_d g_d H_s[d].
// The backward (dreaming differentiates the actor's jet in its parameters) evaluates again and
// runs all of this in reverse: the assembly, the reverse passes bottom-up, then the forward pass
// top-down.
#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "athletes/numerics/host_mlp_hessian.hpp"

namespace athletes::host_mlp_hessian_detail {

struct Forward {
  std::vector<at::Tensor> inputs;      // per layer, its input slots [1 + K, B, in] (the first: the input jet)
  std::vector<at::Tensor> pre;         // per hidden layer [1 + K, B, H]: the tangents ż_k in slots 1.. (slot 0 unused)
  std::vector<at::Tensor> d1, d2, d3;  // per hidden layer, σ', σ'', σ''' [B, H]
  at::Tensor output;                   // [1 + K, B, A]: o and its tangents
};

// One output's reverse pass: per layer, the adjoint slots of its output before the activation
// (δ) and of its input (g).
struct Reverse {
  std::vector<at::Tensor> delta, adjoint;
};

struct Evaluation {
  Jet y;
  Forward f;
  std::vector<Reverse> reverses;  // per output
};

struct Adjoints {
  at::Tensor stacked, input_hessian;
  std::vector<at::Tensor> weights, biases;
};

/// y's jet and its tape from the stacked input jet [1 + K, B, I] and the input's Hessian [B, I,
/// K, K] (undefined: zero).
template <class T>
Evaluation evaluate(const at::Tensor& stacked, const at::Tensor& input_hessian, const MlpJetLayers& net, const MlpOutputMap& map);

/// The reverse of evaluate(): from the adjoints of y's value [B, U], Jacobian [B, U, K] and
/// Hessian [B, U, K, K] to those of the stacked input jet, the input Hessian and the parameters.
template <class T>
Adjoints backward(const at::Tensor& stacked, const at::Tensor& input_hessian, const MlpJetLayers& net, const MlpOutputMap& map,
                  const Evaluation& e, const at::Tensor& value_bar, const at::Tensor& jacobian_bar, const at::Tensor& hessian_bar);

/// φ_u at one row's o [A]: its value, gradient [A], Hessian [A, A] and, where `third` is given,
/// its third derivatives [A, A, A].
template <class T>
T output_map(const MlpOutputMap& map, const T* o, std::int64_t A, std::int64_t u, T* grad, T* hess, T* third) {
  std::fill(hess, hess + A * A, T(0));
  if (third) std::fill(third, third + A * A * A, T(0));
  if (map.kind == MlpOutputMap::Kind::clamp) {
    const T low = static_cast<T>(map.low[u]), high = static_cast<T>(map.high[u]);
    std::fill(grad, grad + A, T(0));
    grad[u] = o[u] > low && o[u] < high ? T(1) : T(0);
    return std::max(std::min(o[u], high), low);
  }
  // p = softmax(o), y = Σ f_a p_a: g_a = ∂y/∂o_a = p_a (f_a − y), H_ab = δ_ab g_a − p_b g_a − p_a g_b,
  // and with ∂p_a/∂o_c = P_ac = p_a (δ_ac − p_c): T_abc = δ_ab H_ac − P_bc g_a − p_b H_ac − P_ac g_b − p_a H_bc.
  T top = o[0];
  for (std::int64_t a = 1; a < A; ++a) top = std::max(top, o[a]);
  T total = 0, y = 0;
  for (std::int64_t a = 0; a < A; ++a) total += (grad[a] = std::exp(o[a] - top));
  for (std::int64_t a = 0; a < A; ++a) y += static_cast<T>(map.forces[a]) * (grad[a] /= total);
  std::vector<T> p(grad, grad + A);
  for (std::int64_t a = 0; a < A; ++a) grad[a] = p[a] * (static_cast<T>(map.forces[a]) - y);
  for (std::int64_t a = 0; a < A; ++a)
    for (std::int64_t b = 0; b < A; ++b) hess[a * A + b] = (a == b ? grad[a] : T(0)) - p[b] * grad[a] - p[a] * grad[b];
  if (third) {
    auto P = [&](std::int64_t a, std::int64_t c) { return p[a] * ((a == c ? T(1) : T(0)) - p[c]); };
    for (std::int64_t a = 0; a < A; ++a)
      for (std::int64_t b = 0; b < A; ++b)
        for (std::int64_t c = 0; c < A; ++c)
          third[(a * A + b) * A + c] = (a == b ? hess[a * A + c] : T(0)) - P(b, c) * grad[a] - p[b] * hess[a * A + c] -
                                       P(a, c) * grad[b] - p[a] * hess[b * A + c];
  }
  return y;
}

}  // namespace athletes::host_mlp_hessian_detail
