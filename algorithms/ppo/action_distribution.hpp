#pragma once
// A policy's action distribution for a batch: diagonal Gaussian or Categorical.
#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

namespace athletes {

struct ActionDistribution {
  bool discrete = false;
  at::Tensor mean, log_std;  // Gaussian [B, A]
  at::Tensor logits;         // Categorical [B, n]

  at::Tensor sample(at::Generator& gen) const;         // no gradient
  at::Tensor rsample(const at::Tensor& noise) const;  // reparameterised (Gaussian)
  /// Categorical: a straight-through Gumbel-softmax sample [B, n], exactly one-hot in the
  /// forward pass with the relaxed sample's gradient (the dreaming update's differentiable path).
  at::Tensor rsample_straight_through(at::Generator& gen, double temperature = 1.0) const;
  at::Tensor mode() const;
  at::Tensor log_prob(const at::Tensor& action) const;  // [B]
  at::Tensor entropy() const;                           // [B]
  /// KL(this ‖ other) per sample, [B].
  at::Tensor kl(const ActionDistribution& other) const;
  /// Own copies of the parameters (views of log σ would see the optimizer's in-place steps).
  ActionDistribution detached_copy() const;
  /// The rows `rows` of the batch.
  ActionDistribution rows(const at::Tensor& rows) const;
};

}  // namespace athletes
