#pragma once
// PPO's targets for a rollout (Alg. 8 Monte-Carlo returns or GAE(λ), then Alg. 9: returns
// standardised over the batch, advantages R̃ − v_old), flattened into the batch its updaters use.
#include "algorithms/ppo/actor_critic_updater.hpp"
#include "algorithms/ppo/ppo.hpp"

namespace athletes {

class Rollout;

/// The critic's scale: μ, σ of the returns it was last fitted to (its values are standardised).
struct ReturnScale {
  double mean = 0, std = 1;
};

/// `bootstrap` [T, B] float32: v(o_final) where a row was truncated. `scale` is the critic's
/// scale at collection and becomes the new batch's.
RolloutBatch prepare_batch(const Rollout& rollout, const at::Tensor& bootstrap, const PPO::Config& config, ReturnScale& scale,
                           c10::Device device);

}  // namespace athletes
