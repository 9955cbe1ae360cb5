#pragma once
// The Euler–Lagrange equation d/dt ∂L/∂q̇ − ∂L/∂q = F solved for q̈ (Eq. 2.3):
//
//   M_ij = ∂²L/∂q̇_i∂q̇_j,   C_ij = ∂²L/∂q̇_i∂q_j,   M q̈ = ∇_q L − C q̇ + F
//
// (C's orientation matters: its transpose reproduces the pendulum but not the cartpole). M is
// solved, never inverted; a regulariser εI keeps an untrained network's M away from singular.
#include <ATen/core/Tensor.h>

#include "athletes/numerics/derivatives.hpp"
#include "athletes/numerics/jet.hpp"

namespace athletes {

struct LagrangianTerms {
  at::Tensor grad_q;             // ∇_q L [B, N]
  at::Tensor mass;               // M [B, N, N]
  at::Tensor coupling;           // C [B, N, N], or undefined when only C q̇ is known:
  at::Tensor coupling_velocity;  // C q̇ [B, N] (used when `coupling` is undefined)
};

/// From the jet of L [B, 1] with respect to x = (q, q̇).
LagrangianTerms lagrangian_terms(const Jet& L, std::int64_t N);
/// From L's gradient and Hessian with respect to x = (q, q̇) (any derivative path).
LagrangianTerms lagrangian_terms(const Derivatives& d, std::int64_t N);

/// The N + 1 directions (e_{q̇_1}, ..., e_{q̇_N}, (q̇, 0)) at the states x [B, 2N]: [B, 2N, N + 1].
at::Tensor euler_lagrange_directions(const at::Tensor& x);
/// From L's gradient and its Hessian in euler_lagrange_directions(x): M and C q̇ without the rest
/// of the Hessian.
LagrangianTerms lagrangian_terms_directional(const Derivatives& d, std::int64_t N);

/// q̈ [B, N]; force [B, N] or undefined (none).
at::Tensor euler_lagrange_accelerations(const LagrangianTerms& t, const at::Tensor& qdot, const at::Tensor& force,
                                        double mass_regularizer);

}  // namespace athletes
