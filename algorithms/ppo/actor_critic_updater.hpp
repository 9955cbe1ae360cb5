#pragma once
// One step of PPO's update (Proximal, then optionally Dreaming), listed in its config. Updaters
// are a registry kind of their own, typed for what they update: an updater registered for
// another agent family is not found here, so a mismatched pairing fails when the config is read,
// at the key's file and line.
#include <ATen/core/Tensor.h>

#include <string>

#include "athletes/agent.hpp"
#include "athletes/metrics.hpp"
#include "athletes/registry.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

struct ActorCritic;

/// A rollout flattened to rows (N = T·B) with PPO's targets (Alg. 8, 9).
struct RolloutBatch {
  at::Tensor observations;      // [N, obs]
  at::Tensor states;            // [N, 2N'] generalised states (physical environments), else undefined
  at::Tensor actions;           // [N] int64 or [N, A]
  at::Tensor previous_actions;  // [N, A'] encoded for the critic (one-hot for discrete)
  at::Tensor log_probs;         // [N] behaviour policy
  at::Tensor advantages;        // [N]
  at::Tensor returns;           // [N] the critic's targets (standardised returns R̃ by default)
  at::Tensor values;            // [N] v_old
};

class ActorCriticUpdater {
 public:
  virtual ~ActorCriticUpdater() = default;
  virtual Metrics update(ActorCritic& networks, const RolloutBatch& batch, UpdateContext& context) = 0;
  /// Where this updater's metrics go in a report: `prefix.name`, or unprefixed for "".
  virtual const std::string& metrics_prefix() const = 0;
  virtual void save(TensorMap& out, const std::string& prefix) const {}
  virtual void load(const TensorMap& in, const std::string& prefix) {}
};

ATHLETES_DECLARE_KIND(ActorCriticUpdater);

}  // namespace athletes
