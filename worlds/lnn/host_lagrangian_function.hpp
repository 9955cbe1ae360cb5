#pragma once
// LNNc's step x -> x' on the host kernels (host_lagrangian_fit.hpp) as an autograd function of
// the network input's jet and of x: forward and backward are one kernel call each (the backward
// recomputes the forward), so dreaming and planning run the Lagrangian without its graph of small
// ATen ops; what builds the jet (features, the actor's derivatives) stays ATen and autograd
// carries the adjoints on to x, the action and the actor. The parameters are constants here
// (dreaming steps only the actor; their gradients are the fit's business).
#include <ATen/core/Tensor.h>

#include <vector>

#include "worlds/lnn/host_lagrangian_fit.hpp"

namespace athletes {

/// z [B, F], tangents [B, K, F], curvatures [B, F, K, K] (undefined: z affine in x), jacobian_q
/// [B, F, N], x [B, 2N]; hidden layers' W [out, in] and b [out]; head [H_last] (the summed output
/// weights). CPU, float32 or float64, all of one dtype. Rows whose q̈ is not finite come out NaN.
at::Tensor host_lagrangian_step(const HostLagrangianProblem& problem, const at::Tensor& z, const at::Tensor& tangents,
                                const at::Tensor& curvatures, const at::Tensor& jacobian_q, const at::Tensor& x,
                                const std::vector<at::Tensor>& weights, const std::vector<at::Tensor>& biases,
                                const at::Tensor& head);

}  // namespace athletes
