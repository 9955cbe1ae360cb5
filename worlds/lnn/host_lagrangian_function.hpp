#pragma once
// LNNc's step x -> x' on the host kernels (host_lagrangian_fit.hpp) as an autograd function of
// the network input's jet and of x: forward and backward are one kernel call each (the backward
// recomputes the forward), so dreaming and planning run the Lagrangian without its graph of small
// ATen ops. The network input's jet (the features and the actor's derivatives along the
// directions) is a second such function; autograd carries the adjoints on to x, the action and
// the actor. The parameters are constants here
// (dreaming steps only the actor; their gradients are the fit's business).
#include <ATen/core/Tensor.h>

#include <vector>

#include "worlds/common/state_encoding.hpp"
#include "worlds/lnn/host_lagrangian_fit.hpp"

namespace athletes {

/// z [B, F], tangents [B, K, F], curvatures [B, F, K, K] (undefined: z affine in x), jacobian_q
/// [B, F, N], x [B, 2N]; hidden layers' W [out, in] and b [out]; head [H_last] (the summed output
/// weights). CPU, float32 or float64, all of one dtype. Rows whose q̈ is not finite come out NaN.
at::Tensor host_lagrangian_step(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                const at::Tensor& curvatures, const at::Tensor& jacobian_q, const at::Tensor& x,
                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                const at::Tensor& head);

/// The network input's jet in the N + 1 Euler–Lagrange directions (host_lagrangian_inputs.hpp)
/// as an autograd function of x and of the action's jet, with a hand-written backward
/// (host_lagrangian_inputs_backward.hpp): what host_lagrangian_step takes, without the features'
/// graph of small ATen operators.
struct HostLagrangianInputJet {
  at::Tensor z, tangents, curvatures, jacobian_q;  // [B, F], [B, K, F], [B, F, K, K], [B, F, N]
};

/// `mean`, `inv_std` [encoding size] standardise the features (undefined: none); the action's
/// `value` [B, U] is already divided by its scale, `jacobian` [B, U, 2N] and `hessian`
/// [B, U, 2N, 2N] (undefined: a constant action; no curvature) are not, `inverse_scale` [U]
/// scales them. CPU, float32 or float64, all of x's dtype.
HostLagrangianInputJet host_lagrangian_input_jet(const StateEncoding& encoding, const at::Tensor& mean, const at::Tensor& inv_std,
                                                 const at::Tensor& x, const at::Tensor& value, const at::Tensor& jacobian,
                                                 const at::Tensor& hessian, const at::Tensor& inverse_scale);

/// One integrator stage (RK4's, or any integrator's the fused step does not serve) on the host
/// kernels: q̈ [B, N] from the network input's jet, as an autograd function of that jet and —
/// where they require a gradient (the fit) — of the hidden layers' parameters and the head, whose
/// gradients it then forms too (keeping the forward's tape for that one backward). `force`
/// [B, N] (undefined: none): a generalised force on the equation's right side, M q̈ = ∇_q L −
/// C q̇ + Q, differentiable too (LNNc's input force B·u and force network stay in ATen). `penalty`:
/// also the mass penalty's mean relu(−λ_min(sym M))² (a number; undefined otherwise). Rows whose
/// q̈ is not finite come out NaN. Same dtypes and devices as host_lagrangian_step.
struct HostLagrangianStageResult {
  at::Tensor qdd, penalty;
  std::int64_t indefinite = 0, failed = 0;  // rows whose M + εI is not positive definite; whose q̈ is not finite
};
HostLagrangianStageResult host_lagrangian_stage(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                                const at::Tensor& curvatures, const at::Tensor& jacobian_q,
                                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                                const at::Tensor& head, bool penalty, const at::Tensor& force = {});

}  // namespace athletes
