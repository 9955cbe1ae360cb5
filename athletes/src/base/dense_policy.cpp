#include "athletes/dense_policy.hpp"

#include <cmath>
#include <stdexcept>

namespace athletes {

void validate(const DensePolicy& p) {
  if (p.layers.empty()) throw std::invalid_argument("the policy has no layers");
  for (std::size_t l = 0; l < p.layers.size(); ++l) {
    const auto& L = p.layers[l];
    const std::string where = "layer " + std::to_string(l) + ": ";
    if (L.inputs <= 0 || L.outputs <= 0) throw std::invalid_argument(where + "empty");
    if (static_cast<std::int64_t>(L.weight.size()) != L.inputs * L.outputs || static_cast<std::int64_t>(L.bias.size()) != L.outputs)
      throw std::invalid_argument(where + "weights of the wrong size");
    if (l > 0 && L.inputs != p.layers[l - 1].outputs) throw std::invalid_argument(where + "does not take the previous layer's outputs");
    for (float v : L.weight)
      if (!std::isfinite(v)) throw std::invalid_argument(where + "a weight is not finite (the run diverged?)");
    for (float v : L.bias)
      if (!std::isfinite(v)) throw std::invalid_argument(where + "a bias is not finite (the run diverged?)");
  }
  if (p.output == DensePolicy::Output::clipped_mean &&
      (static_cast<std::int64_t>(p.low.size()) != p.output_size() || p.high.size() != p.low.size()))
    throw std::invalid_argument("the action box does not match the policy's outputs");
  if (!p.observation_shift.empty() &&
      (static_cast<std::int64_t>(p.observation_shift.size()) != p.observation_size() ||
       p.observation_scale.size() != p.observation_shift.size()))
    throw std::invalid_argument("the observation normaliser does not match the policy's inputs");
}

}  // namespace athletes
