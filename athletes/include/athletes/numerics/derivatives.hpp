#pragma once
// Batched first and second derivatives of a scalar function f: [B, D] -> [B] (one value per
// sample), three ways:
//   loop        one sample at a time (the naive baseline of the thesis's Table 4.1);
//   autograd    batched: one backward of Σ_b f for the gradient, then one backward per input
//               dimension on the summed gradient for the Hessian rows (the thesis's method);
//               `create_graph` keeps them differentiable (training needs it);
//   closed form forward propagation of jets through the function's ops (athletes/numerics/jet.hpp):
//               no double backward at all.
// All return the gradient [B, D] and the dense Hessian [B, D, D].
#include <ATen/core/Tensor.h>

#include <functional>

#include "athletes/numerics/jet.hpp"

namespace athletes {

using ScalarFunction = std::function<at::Tensor(const at::Tensor&)>;  // [B, D] -> [B]
using JetFunction = std::function<Jet(const Jet&)>;                  // jet of [B, D] -> jet of [B, 1]
using VectorFunction = std::function<at::Tensor(const at::Tensor&)>;  // [B, D] -> [B, U]

struct Derivatives {
  at::Tensor gradient;  // [B, D]
  at::Tensor hessian;   // [B, D, D] (undefined when only the gradient was asked for)
};

at::Tensor jacobian_loop(const ScalarFunction& f, const at::Tensor& x);
Derivatives hessian_loop(const ScalarFunction& f, const at::Tensor& x);

at::Tensor jacobian_autograd(const ScalarFunction& f, const at::Tensor& x, bool create_graph = false);
Derivatives hessian_autograd(const ScalarFunction& f, const at::Tensor& x, bool create_graph = false);

Derivatives hessian_closed_form(const JetFunction& f, const at::Tensor& x);

/// The jet of f(x) for the jet of x by the chain rule, with f's own first and second
/// derivatives from autograd (create_graph, so the result stays differentiable in x and in f's
/// parameters): U backward passes for the gradients and U · D more for the Hessians. The
/// fallback for functions that are not written in jet ops; a function that is costs one
/// forward pass of jets instead (actor_critic.cpp's policy, the classic observations).
Jet jet_by_autograd(const VectorFunction& f, const Jet& x);

/// The Hessian of a function whose sparsity pattern is known (`pattern`: [D, D] bool, symmetric;
/// a separable f = Σ_i g(x_i) has the identity, a chain Σ_i g(x_i, x_{i+1}) a band). Columns that
/// share no nonzero row are seeded together (greedy colouring, Curtis–Powell–Reid / Coleman–Moré),
/// so it takes one Hessian-vector product per colour instead of one per dimension, and the dense
/// result is written once. Entries outside the pattern are taken to be zero: a wrong pattern
/// gives a wrong Hessian (tests compare with hessian_autograd). `colours`, if given, receives
/// how many products it took.
Derivatives hessian_sparse(const ScalarFunction& f, const at::Tensor& x, const at::Tensor& pattern, std::int64_t* colours = nullptr);

}  // namespace athletes
