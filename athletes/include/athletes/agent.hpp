#pragma once
// Everything that acts is an agent: PPO, Dyna (which wraps another agent), a user's plugin.
// An agent acts and learns; whoever steps an environment (the runner for real data, Dyna's
// planner for imagined data) owns the Rollout it records:
//
//   collector --ActInput--> Agent::act --> Decision {action, sample, log_prob, value}
//        | steps its Environment with decision.action, writes a Rollout row
//        v
//   Agent::update(const Rollout&, UpdateContext&)
#include <ATen/core/Tensor.h>

#include <string>

#include "athletes/metrics.hpp"
#include "athletes/dense_policy.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

class Actor;
class Rollout;
class WorldModel;

/// What an update may use besides the rollout: a world model (for dreaming), passed down from a
/// Dyna agent to its model-free agent and on to that agent's updaters.
struct UpdateContext {
  WorldModel* world_model = nullptr;
  bool imagined = false;       // the rollout was planned in the world model, not collected for real
  bool model_trusted = true;   // the owner's verdict on the world model (Dyna's planning gate)
  // The range of the states the world model was fitted on, per state entry ([2N]; undefined:
  // unknown): where a model's predictions and a critic's values are backed by data.
  at::Tensor support_low, support_high;
  // How far the rollout's data can be trusted, in [0, 1] (Dyna's `trust` for imagined data): the
  // update's learning rates scale by it, and at 0 it is skipped. A rate, not a loss weight: Adam's
  // steps do not change when the loss is scaled.
  double trust = 1.0;
  // How far the run has come: its real steps ÷ the runner's budget (total_steps), in [0, 1]. For
  // schedules over the run (PPO's `lr_schedule`), resumable because it is derived from the steps.
  double progress = 0.0;
};

/// What an agent sees when it acts for a batch of sub-environments.
struct ActInput {
  at::Tensor observation;      // [B, obs] float32
  at::Tensor previous_action;  // [B, A'] the previous action, encoded (one-hot for Discrete), zeros at an episode's start
};

/// An agent's choice for each sub-environment, with what learning from it needs.
struct Decision {
  at::Tensor action;    // for the environment: Discrete int64 [B], Box float32 [B, *shape] inside the Box
  at::Tensor sample;    // as the policy drew it (log_prob is of this); undefined: the same as `action`
  at::Tensor log_prob;  // [B] float32, or undefined
  at::Tensor value;     // [B] float32, or undefined
  const at::Tensor& drawn() const { return sample.defined() ? sample : action; }
};

class Agent {
 public:
  virtual ~Agent() = default;

  /// A stochastic decision for collection (draws from the agent's random stream).
  virtual Decision act(const ActInput& input) = 0;
  /// The policy's deterministic action (the mode) for evaluation; draws nothing, records nothing.
  virtual at::Tensor act_deterministic(const at::Tensor& observation) = 0;
  /// The policy as a world model sees it (u(x) with gradient), or null.
  virtual const Actor* actor() const { return nullptr; }
  /// The deterministic policy as plain data for `athletes export`; an agent whose policy is not
  /// a feed-forward network of the supported kind throws std::invalid_argument saying why.
  virtual DensePolicy dense_policy() const;
  /// The world model a model-based agent learns, or null.
  virtual const WorldModel* world_model() const { return nullptr; }

  /// Learns from a complete rollout (its rows and the step in flight after them).
  virtual Metrics update(const Rollout& rollout, UpdateContext& context) = 0;

  virtual void save(TensorMap& out, const std::string& prefix) const = 0;
  virtual void load(const TensorMap& in, const std::string& prefix) = 0;
};

}  // namespace athletes
