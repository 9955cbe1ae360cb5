#include "worlds/common/random_transitions.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <stdexcept>

#include "athletes/environment.hpp"
#include "athletes/physics.hpp"

namespace athletes {

Transitions random_transitions(Environment& env, std::int64_t steps, std::uint64_t seed) {
  const auto physics = physics_of(env);
  if (!physics) throw std::invalid_argument(env.spec().id + " has no physics to record states with");
  const auto& spec = env.spec();
  const std::int64_t B = spec.num_envs;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  env.reset(seed);
  std::vector<at::Tensor> xs, us, xns, rs, cs;
  for (std::int64_t t = 0; t < steps; ++t) {
    at::Tensor action;
    if (spec.action_space.is_discrete()) {
      action = at::randint(spec.action_space.n, {B}, gen, at::kLong);
    } else {
      auto lo = at::tensor(spec.action_space.low, at::kDouble), hi = at::tensor(spec.action_space.high, at::kDouble);
      action = (lo + (hi - lo) * at::rand({B, spec.action_space.flat_size()}, gen, at::kDouble)).to(at::kFloat);
    }
    const at::Tensor x = physical(env).state();
    const at::Tensor u = physical_input(spec, action).to(at::kDouble);
    const StepResult r = env.step(action);
    // The simulator's own equations give the state reached before an auto-reset (bit-exact
    // with the real step: both instantiate one template).
    const at::Tensor x_next = physics->step(x, u);
    xs.push_back(x);
    us.push_back(u);
    xns.push_back(x_next);
    rs.push_back(r.reward.clone());
    cs.push_back(1.0 - r.terminated.to(at::kDouble));
  }
  return {at::cat(xs), at::cat(us), at::cat(xns), at::cat(rs), at::cat(cs)};
}

}  // namespace athletes
