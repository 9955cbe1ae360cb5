#pragma once
// A plain MLP's forward pass — Linear layers, one activation between them, none after the last —
// on HostMlp (host_mlp.hpp), as an autograd function of the input and of every layer's weights
// and biases. Why: dreaming evaluates PPO's actor and critic on 1,024 imagined rows at every step
// and backpropagates through both to the actor and to the state. Through torch::nn that is ~5 ATen
// ops and as many backward nodes per layer: 0.92–0.95 CPU-ms per forward + backward of a 2 × 64
// tanh network on 1,024 rows, against 0.40 here (bench/host_mlp).
#include "athletes/numerics/host_mlp_jet.hpp"  // MlpJetLayers

namespace athletes {

/// Whether host_mlp serves these: CPU float32, a [rows, in] input, contiguous parameters whose
/// widths chain, and an activation HostMlp computes as torch does (LeakyReLU's slope 0.01).
bool host_mlp_serves(const at::Tensor& x, const MlpJetLayers& layers);

/// The network's output [rows, out] at x, differentiable (first order) in x and the parameters;
/// the same values and gradients as composing the modules, to float32 rounding. One backward per
/// graph: the forward's tape is released by it (a second one throws).
at::Tensor host_mlp(const at::Tensor& x, const MlpJetLayers& layers);

}  // namespace athletes
