#pragma once
// The Euler–Lagrange equation d/dt ∂L/∂q̇ − ∂L/∂q = F solved for q̈ (Eq. 2.3):
//
//   M_ij = ∂²L/∂q̇_i∂q̇_j,   C_ij = ∂²L/∂q̇_i∂q_j,   M q̈ = ∇_q L − C q̇ + F
//
// (C's orientation matters: its transpose reproduces the pendulum but not the cartpole). M is
// solved, never inverted; a regulariser εI keeps an untrained network's M away from singular.
#include <ATen/core/Tensor.h>

#include "athletes/derivatives.hpp"
#include "athletes/jet.hpp"

namespace athletes {

struct LagrangianTerms {
  at::Tensor grad_q;    // ∇_q L [B, N]
  at::Tensor mass;      // M [B, N, N]
  at::Tensor coupling;  // C [B, N, N]
};

/// From the jet of L [B, 1] with respect to x = (q, q̇).
LagrangianTerms lagrangian_terms(const Jet& L, std::int64_t N);
/// From L's gradient and Hessian with respect to x = (q, q̇) (any derivative path).
LagrangianTerms lagrangian_terms(const Derivatives& d, std::int64_t N);

/// q̈ [B, N]; force [B, N] or undefined (none).
at::Tensor euler_lagrange_accelerations(const LagrangianTerms& t, const at::Tensor& qdot, const at::Tensor& force,
                                        double mass_regularizer);

}  // namespace athletes
