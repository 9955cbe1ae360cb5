#pragma once
// Everything that acts is an agent: PPO, Dyna (which wraps another agent), a user's plugin.
// A runner alternates Environment::step(action) -> StepResult and Agent::step(StepResult) -> action.
#include <ATen/core/Tensor.h>

#include <string>

#include "athletes/metrics.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

class Actor;
class WorldModel;
struct StepResult;

/// What an update may use besides the agent's own data: a world model (for dreaming), passed
/// down from a Dyna agent to its model-free agent and on to that agent's updaters.
struct UpdateContext {
  WorldModel* world_model = nullptr;
  bool imagined = false;  // the data came from planning in a world model
};

class Agent {
 public:
  virtual ~Agent() = default;

  /// Records `result` (the environment's reply to the previous action, or a reset) and returns
  /// the next action: Discrete int64 [B], Box float32 [B, *shape].
  virtual at::Tensor step(const StepResult& result) = 0;
  /// An action for `observation` without recording anything (deterministic: the mode).
  virtual at::Tensor act(const at::Tensor& observation, bool deterministic) = 0;
  /// Forget the episode in progress (e.g. before evaluation episodes on another environment).
  virtual void begin_episodes() {}
  /// The episode in progress (the step in flight, the previous action), to continue it after
  /// acting in another environment: Dyna plans in a surrogate between two real steps.
  virtual TensorMap episode_state() const { return {}; }
  virtual void restore_episode(const TensorMap& state) {}
  /// Drop the recorded rollout without learning from it.
  virtual void discard_rollout() {}
  /// The policy as a world model sees it (u(x) with gradient), or null.
  virtual const Actor* actor() const { return nullptr; }

  /// True when enough data is recorded for update().
  virtual bool ready() const = 0;
  virtual Metrics update(UpdateContext& context) = 0;

  virtual void save(TensorMap& out, const std::string& prefix) const = 0;
  virtual void load(const TensorMap& in, const std::string& prefix) = 0;
};

}  // namespace athletes
