#pragma once
// The jet (jet.hpp) of a plain MLP — Linear layers with one activation between them, none after
// the last — on fused host kernels, as an autograd function of the input jet and of the layers'
// parameters. The ATen composition of ops::linear and the activation's jet op builds ~20 small
// ops per layer and as many backward nodes; here a layer is one product over all of the jet's
// rows (value, the K tangents and the K(K + 1)/2 distinct curvatures stacked) and one pass over them, and the
// backward is the same in reverse. Full-mode world models evaluate the actor's jet at every
// imagined step (dreaming's and planning's), where the ATen composition took ~20 % of a default
// LBPO run in its forward alone (perf, 3,072 steps).
#include <vector>

#include "athletes/numerics/jet.hpp"
#include "athletes/numerics/activation.hpp"

namespace athletes {

struct MlpJetLayers {
  std::vector<at::Tensor> weights;  // [out, in] per layer
  std::vector<at::Tensor> biases;   // [out] per layer
  Activation activation = Activation::tanh;
  double negative_slope = 0.01;  // LeakyReLU's
};

/// Whether host_mlp_jet serves these: CPU, float32 or float64, the input and every parameter of
/// one dtype, widths that chain.
bool host_mlp_jet_serves(const Jet& input, const MlpJetLayers& layers);

/// The network's jet at `input`: the same values and derivatives as composing ops::linear and
/// the activation's jet op, differentiable (first order) in the input jet and the parameters.
/// The output's Hessian is always defined.
Jet host_mlp_jet(const Jet& input, const MlpJetLayers& layers);

}  // namespace athletes
