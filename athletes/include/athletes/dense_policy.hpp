#pragma once
// A trained policy as plain data: the layers of a feed-forward network, their activation and how
// the output becomes the deterministic action (what Agent::dense_policy() gives; `athletes
// export` writes it out, athletes/tools/policy_export.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "athletes/numerics/activation.hpp"

namespace athletes {

struct DenseLayer {
  std::int64_t inputs = 0, outputs = 0;
  std::vector<float> weight;  // [outputs][inputs], row-major (torch.nn.Linear's layout)
  std::vector<float> bias;    // [outputs]
};

struct DensePolicy {
  enum class Output { argmax, clipped_mean };
  std::string environment;          // the registered id the policy was trained on
  std::vector<DenseLayer> layers;   // each but the last followed by `activation`
  Activation activation = Activation::tanh;
  Output output = Output::argmax;   // Discrete: the index of the largest logit; Box: the mean clipped to [low, high]
  std::vector<float> low, high;     // clipped_mean: the action box
  // An observation normaliser, folded in: the network sees (o − shift) · scale (empty: none).
  std::vector<float> observation_shift, observation_scale;

  std::int64_t observation_size() const { return layers.empty() ? 0 : layers.front().inputs; }
  /// Box: the action's size; Discrete: the number of actions.
  std::int64_t output_size() const { return layers.empty() ? 0 : layers.back().outputs; }
};

/// Checks shapes and finiteness; throws std::invalid_argument saying what is wrong.
void validate(const DensePolicy& policy);

}  // namespace athletes
