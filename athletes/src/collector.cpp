#include "athletes/collector.hpp"

#include <ATen/ATen.h>

#include "athletes/agent.hpp"

namespace athletes {

Collector::Collector(Environment& env, std::int64_t rollout_steps, c10::Device device)
    : env_(env), rollout_(env.spec(), rollout_steps, device) {}

void Collector::start(const StepResult& first, Agent& agent) {
  rollout_.restart();
  act(first, agent);
}

void Collector::act(const StepResult& r, Agent& agent) {
  at::NoGradGuard no_grad;
  const Decision d = agent.act({r.observation, rollout_.previous_action()});
  rollout_.begin(r.observation, r.state, d);
}

const StepResult& Collector::step(Agent& agent) {
  const at::Tensor& action = rollout_.pending_applied_action;
  set_acting_policy(env_, agent.actor());  // a full-mode world model's dynamics contain the actor
  last_ = env_.step(action.is_cpu() ? action : action.cpu());
  rollout_.complete(last_);
  act(last_, agent);
  return last_;
}

void Collector::save(TensorMap& out, const std::string& prefix) const {
  rollout_.save(out, prefix + "rollout.");
}

void Collector::load(const TensorMap& in, const std::string& prefix) {
  rollout_.load(in, prefix + "rollout.");
}

}  // namespace athletes
