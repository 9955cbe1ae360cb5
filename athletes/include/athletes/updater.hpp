#pragma once
// One step of an agent's update (PPO: Proximal, then optionally Dreaming), listed in its config.
#include "athletes/metrics.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

struct UpdateContext;

/// The agent-specific view an updater works on. Each agent family defines its own (PPO's holds
/// the actor, the critic, their optimizers and the rollout batch) and updaters cast to it.
class UpdateTarget {
 public:
  virtual ~UpdateTarget() = default;
};

class Updater {
 public:
  virtual ~Updater() = default;
  virtual Metrics update(UpdateTarget& target, UpdateContext& context) = 0;
  virtual void save(TensorMap& out, const std::string& prefix) const {}
  virtual void load(const TensorMap& in, const std::string& prefix) {}
};

}  // namespace athletes
