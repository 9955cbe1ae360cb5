#pragma once
// The value, Jacobian and Hessian of y = φ(MLP(s(x))) — a plain MLP after an input jet s(x),
// followed by a fixed output map φ — by forward-over-reverse passes on the host kernels, without
// a graph. The forward pass carries the K tangents (1 + K slots per layer), the reverse pass the
// adjoint of each output and its K tangents (another 1 + K slots), so the cost grows as K. The
// stacked jet (host_mlp_jet.hpp) carries 1 + K + K² slots and autograd's double backward runs
// K + 1 backward graphs of small ops: measured on InvertedPendulum (K = 4), the stacked jet cost
// 1.6× autograd's fit step. Full mode needs the actor's jet in the world model's fit and in
// planning (without a gradient: no tape is kept) and in dreaming, which differentiates it in the
// actor's parameters: with gradient mode on, this is an autograd function whose backward runs
// the passes in reverse (host_mlp_hessian_backward.cpp).
#include <vector>

#include "athletes/numerics/jet.hpp"
#include "athletes/numerics/host_mlp_jet.hpp"

namespace athletes {

/// φ after the network's last layer o [B, A]:
///  - clamp: y = clamp(o, low, high) per output (U = A), the derivatives zero outside (low, high)
///    as ops::clamp (a Gaussian policy's mean clipped to its Box);
///  - expected_input: y = Σ_a f_a softmax(o)_a (U = 1), a Categorical policy's expected physical
///    input with f the actions' forces.
struct MlpOutputMap {
  enum class Kind { clamp, expected_input };
  Kind kind = Kind::clamp;
  std::vector<double> low, high;  // clamp: one per output
  std::vector<double> forces;     // expected_input: one per action
};

/// Whether host_mlp_hessian serves these: host_mlp_jet_serves, and a map that fits the last
/// layer's width.
bool host_mlp_hessian_serves(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map);

/// y's jet in the input jet's K inputs: value [B, U], Jacobian [B, U, K], Hessian [B, U, K, K]
/// (always defined), in the input's dtype; differentiable (first order) in every part of the
/// input jet and in the layers' parameters when gradient mode is on.
Jet host_mlp_hessian(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map);

}  // namespace athletes
