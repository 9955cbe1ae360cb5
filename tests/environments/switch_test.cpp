// Real and surrogate environments behind one interface; switching mid-run continues exactly.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include "environments/surrogate/switch_environment.hpp"
#include "support/environments.hpp"
#include "support/tensors.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {
at::Tensor actions(const EnvironmentSpec& spec, at::Generator& g) {
  if (spec.action_space.is_discrete()) return at::randint(spec.action_space.n, {spec.num_envs}, g, at::kLong);
  return (at::rand({spec.num_envs, 1}, g) * 4 - 2).to(at::kFloat);
}
}  // namespace

TEST_CASE("a run that switches real <-> GroundTruth surrogate matches the real run", "[env][switch]") {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    CAPTURE(id);
    auto real = make_env("{type: " + id + ", num_envs: 4}");
    auto switched = make_env("{type: Switch, real: {type: " + id + ", num_envs: 4}, world_model: GroundTruth}");
    auto* sw = dynamic_cast<SwitchEnvironment*>(switched.get());
    REQUIRE(sw);
    real->reset(11);
    switched->reset(11);
    auto g = at::make_generator<at::CPUGeneratorImpl>(5);
    double worst = 0, worst_reward = 0;
    int switches = 0, episodes_ended = 0;
    for (int t = 0; t < 200; ++t) {
      if (t % 25 == 10) {
        sw->switch_environment();
        ++switches;
      }
      auto a = actions(real->spec(), g);
      auto rr = real->step(a);
      auto rs = switched->step(a);
      const auto xr = physical(*real).state(), xs = physical(*switched).state();
      worst = std::max(worst, ((xr - xs).abs() / xr.abs().clamp_min(1.0)).max().item<double>());
      worst_reward = std::max(worst_reward, (rr.reward - rs.reward).abs().max().item<double>());
      REQUIRE(at::equal(rr.terminated, rs.terminated));
      REQUIRE(at::equal(rr.truncated, rs.truncated));
      episodes_ended += rr.terminated.logical_or(rr.truncated).sum().item<int>();
    }
    INFO("max relative state error " << worst << ", reward error " << worst_reward);
    CHECK(switches == 8);
    CHECK(worst <= 1e-12);
    CHECK(worst_reward <= 1e-12);
    if (id == std::string("CartPole-v1")) CHECK(episodes_ended > 0);  // resets were borrowed across switches
  }
}

TEST_CASE("a surrogate can start from recorded states and keep its own time limit", "[env][switch]") {
  auto env = make_env(
      "{type: Surrogate, real: {type: Pendulum-v1, num_envs: 3}, borrow: {reset: false, time_limit: false}, "
      "max_episode_steps: 7}");
  auto* s = dynamic_cast<SurrogateEnvironment*>(env.get());
  REQUIRE(s);
  s->set_start_states(matrix({{0.5, 0.0}, {-0.5, 0.1}}));
  env->reset(1);
  auto x0 = physical(*env).state();
  for (int r = 0; r < 3; ++r) CHECK(std::abs(x0[r][0].item<double>()) == Approx(0.5));
  StepResult res;
  for (int t = 0; t < 7; ++t) res = env->step(at::zeros({3, 1}, at::kFloat));
  CHECK(res.truncated.all().item<bool>());
  CHECK(env->spec().max_episode_steps == 7);
}

TEST_CASE("a surrogate's data bounds truncate imagined episodes that leave the data's range", "[env][switch][bounds]") {
  // Hopper's states have no natural bounds; the start states span rootx ∈ [0, 0.1] (extent 0.1),
  // so with margin 0.5 an imagined state beyond 0.15 (or below −0.05) ends its episode.
  for (const bool with_margin : {false, true}) {
    CAPTURE(with_margin);
    auto env = make_env(std::string("{type: Surrogate, real: {type: Hopper-v4, num_envs: 2}, borrow: {reset: false}") +
                        (with_margin ? ", data_bounds_margin: 0.5}" : "}"));
    auto* s = dynamic_cast<SurrogateEnvironment*>(env.get());
    REQUIRE(s);
    // Every other coordinate spans [−5, 5] (z: [1, 1.5]).
    at::Tensor starts = at::cat({at::full({1, 12}, -5.0, at::kDouble), at::full({1, 12}, 5.0, at::kDouble)});
    starts[0][0] = 0.0, starts[1][0] = 0.1;
    starts[0][1] = 1.0, starts[1][1] = 1.5;
    s->set_start_states(starts);
    env->reset(3);
    at::Tensor x = at::zeros({2, 12}, at::kDouble);
    x.select(1, 1).fill_(1.25);
    x[0][0] = 0.12;  // inside [−0.05, 0.15]: moving forward at 1 m/s stays inside for a step
    x[0][6] = 1.0;
    x[1][0] = 0.12;
    x[1][6] = 20.0;  // 0.16 m in one 8 ms step: outside
    physical(*env).set_state(x);
    StepResult r = env->step(at::zeros({2, 3}, at::kFloat));
    CHECK_FALSE(r.truncated[0].item<bool>());
    CHECK(r.truncated[1].item<bool>() == with_margin);
    CHECK_FALSE(r.terminated[1].item<bool>());  // truncated, not terminated: the critic bootstraps
  }
}
