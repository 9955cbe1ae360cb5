#pragma once
// The gradient and Hessian of a scalar MLP L(z(x)) without forward Hessians per hidden unit:
// forward Jacobians of the pre-activations J_l = ∂a_l/∂x, adjoints δ_l = ∂L/∂h_l by one backward
// sweep, then
//     ∇L = (∂L/∂z) J_z,      H = Σ_l J_lᵀ diag(δ_l ⊙ g''(a_l)) J_l + Σ_f (∂L/∂z_f) H_z[f]
// (the DeLaN layer-by-layer propagation, contracted with the output first). A dense jet would
// push a [B, H, D, D] Hessian through every weight matrix: O·H·D² per sample per layer instead of
// H·D². All ops are ATen ops: autograd trains through the result.
#include "athletes/numerics/derivatives.hpp"
#include "athletes/numerics/jet.hpp"
#include "worlds/common/networks.hpp"

namespace athletes {

/// `net`'s hidden layers with the summed output head (w, b) applied to the jet z [B, F] of x.
Derivatives mlp_scalar_derivatives(const Mlp& net, const Dense& head, const Jet& z);

/// The same in K directions U [B, D, K] of the inputs: the full gradient [B, D] and the Hessian
/// block Uᵀ H U [B, K, K]. The Euler–Lagrange equation needs only M = H_q̇q̇ and (∂²L/∂q̇∂q) q̇,
/// that is the N velocity directions and the one direction (q̇, 0): N + 1 directions, not 2N.
Derivatives mlp_scalar_directional(const Mlp& net, const Dense& head, const Jet& z, const at::Tensor& directions);

}  // namespace athletes
