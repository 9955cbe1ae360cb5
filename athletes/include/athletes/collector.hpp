#pragma once
// Steps an environment with an agent and records what happens in a Rollout: the runner collects
// real data with one, Dyna's planner imagined data with another. The decision for the newest
// observation is always taken (the step in flight), so a full rollout ends with v(o_T) known.
#include <ATen/core/Tensor.h>

#include "athletes/environment.hpp"
#include "athletes/rollout.hpp"

namespace athletes {

class Agent;

class Collector {
 public:
  Collector(Environment& env, std::int64_t rollout_steps, c10::Device device);

  /// Starts episodes from `first` (the environment's reply to a reset) and acts for it.
  void start(const StepResult& first, Agent& agent);
  /// Steps the environment with the pending decision, records the reply in the rollout, and
  /// acts for the observation it brought. The result stays valid until the next step.
  const StepResult& step(Agent& agent);

  Rollout& rollout() { return rollout_; }
  const Rollout& rollout() const { return rollout_; }

  /// The rollout, with the step in flight (the environment saves itself).
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  void act(const StepResult& result, Agent& agent);

  Environment& env_;
  Rollout rollout_;
  StepResult last_;
};

}  // namespace athletes
