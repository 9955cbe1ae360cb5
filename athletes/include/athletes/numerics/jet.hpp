#pragma once
// Second-order forward-mode derivatives ("jets"): a batch of values together with their
// Jacobian and Hessian with respect to D chosen inputs, propagated op by op in closed form.
// This is DeLaN's `der = g'(a) · W · der_prev`, carried to second order:
//
//   linear     v' = W v + b,  J' = W J,          H' = W H
//   pointwise  v' = g(v),     J' = g'(v) J,      H' = g'(v) H + g''(v) J ⊗ J
//   product    v' = a b,      J' = a J_b + b J_a, H' = a H_b + b H_a + J_a ⊗ J_b + J_b ⊗ J_a
//
// so a Lagrangian's Hessian blocks need no double backward. Every op is an ordinary ATen op, so
// autograd differentiates jets in the network's parameters (one backward trains the model).
// The same ops are overloaded for plain tensors: one network definition serves both paths.
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

namespace athletes {

struct Jet {
  at::Tensor value;     // [B, H]
  at::Tensor jacobian;  // [B, H, D]
  at::Tensor hessian;   // [B, H, D, D]; undefined means zero (affine in the inputs so far)

  /// The inputs themselves, x [B, D]: J = I, H = 0.
  static Jet variable(const at::Tensor& x);
  /// A value that does not depend on the D inputs.
  static Jet constant(const at::Tensor& value, std::int64_t inputs);
  std::int64_t inputs() const { return jacobian.size(2); }
  std::int64_t width() const { return value.size(1); }
  at::Tensor hessian_or_zeros() const;
  /// The same jet with the value replaced (derivatives kept): `a_taken` with the actor's
  /// derivatives, for instance.
  Jet with_value(const at::Tensor& v) const { return {v, jacobian, hessian}; }
  /// Value and derivatives in another dtype.
  Jet to(at::ScalarType dtype) const;
  /// Whether autograd records ops on it (grad mode on and a part requiring grad): the host
  /// copies below would cut that graph.
  bool needs_graph() const;
  /// Whether it is float32 in host memory, so to_host() can take it.
  bool on_host_float() const;
};

struct HostJet;
/// A float32 host jet's copy of x (on_host_float(), no graph needed) and back: planning's
/// imagined steps take the observation's jet on host memory (host_jet.hpp).
HostJet to_host(const Jet& x);
Jet from_host(const HostJet& x);

namespace ops {

// ---- affine ----
/// x Wᵀ + b, W [O, H], b [O] or undefined.
at::Tensor linear(const at::Tensor& x, const at::Tensor& W, const at::Tensor& b);
Jet linear(const Jet& x, const at::Tensor& W, const at::Tensor& b);
/// Elementwise x * scale + shift with constant tensors broadcast over the batch ([H] or [B, H]).
at::Tensor affine(const at::Tensor& x, const at::Tensor& scale, const at::Tensor& shift);
Jet affine(const Jet& x, const at::Tensor& scale, const at::Tensor& shift);
at::Tensor scale(const at::Tensor& x, double c);
Jet scale(const Jet& x, double c);
at::Tensor add_constant(const at::Tensor& x, double c);
Jet add_constant(const Jet& x, double c);

// ---- pointwise ----
at::Tensor tanh(const at::Tensor& x);
Jet tanh(const Jet& x);
at::Tensor softplus(const at::Tensor& x);
Jet softplus(const Jet& x);
at::Tensor sigmoid(const at::Tensor& x);
Jet sigmoid(const Jet& x);
at::Tensor sin(const at::Tensor& x);
Jet sin(const Jet& x);
at::Tensor cos(const at::Tensor& x);
Jet cos(const Jet& x);
at::Tensor relu(const at::Tensor& x);
Jet relu(const Jet& x);
at::Tensor leaky_relu(const at::Tensor& x, double slope = 0.01);
Jet leaky_relu(const Jet& x, double slope = 0.01);
at::Tensor elu(const at::Tensor& x);
Jet elu(const Jet& x);
at::Tensor square(const at::Tensor& x);
Jet square(const Jet& x);
at::Tensor rsqrt(const at::Tensor& x);
Jet rsqrt(const Jet& x);
/// Angles wrapped to [−π, π): a sawtooth with slope 1 (the jump has measure zero).
at::Tensor wrap_angle(const at::Tensor& x);
Jet wrap_angle(const Jet& x);

// ---- binary (broadcasting along the feature dimension: [B, H] with [B, 1]) ----
at::Tensor mul(const at::Tensor& a, const at::Tensor& b);
Jet mul(const Jet& a, const Jet& b);
at::Tensor add(const at::Tensor& a, const at::Tensor& b);
Jet add(const Jet& a, const Jet& b);
at::Tensor sub(const at::Tensor& a, const at::Tensor& b);
Jet sub(const Jet& a, const Jet& b);

// ---- structure ----
at::Tensor sum_features(const at::Tensor& x);  // [B, 1]
Jet sum_features(const Jet& x);
at::Tensor mean_features(const at::Tensor& x);  // [B, 1]
Jet mean_features(const Jet& x);
at::Tensor cat(const std::vector<at::Tensor>& xs);  // along the features
Jet cat(const std::vector<Jet>& xs);
at::Tensor columns(const at::Tensor& x, const std::vector<std::int64_t>& index);
Jet columns(const Jet& x, const std::vector<std::int64_t>& index);
/// Layer normalisation over the features with a learned scale and shift.
at::Tensor layer_norm(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta, double eps = 1e-5);
Jet layer_norm(const Jet& x, const at::Tensor& gamma, const at::Tensor& beta, double eps = 1e-5);
/// Multiplies by a constant mask (dropout: mask already scaled by 1/(1-p)).
at::Tensor mask(const at::Tensor& x, const at::Tensor& m);
Jet mask(const Jet& x, const at::Tensor& m);
/// Clipped into [low, high] (constant tensors broadcast over the batch, [H]): derivatives pass
/// strictly inside and are zero where the value is clipped (autograd's rule for min/max).
at::Tensor clamp(const at::Tensor& x, const at::Tensor& low, const at::Tensor& high);
Jet clamp(const Jet& x, const at::Tensor& low, const at::Tensor& high);

}  // namespace ops
}  // namespace athletes
