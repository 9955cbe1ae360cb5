// Gymnasium semantics of the batched environments: seeding, time limits, auto-reset, spaces.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include "athletes/registry.hpp"
#include "support/environments.hpp"
#include "support/tensors.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {
at::Tensor random_actions(const EnvironmentSpec& spec, at::Generator& g) {
  if (spec.action_space.is_discrete()) return at::randint(spec.action_space.n, {spec.num_envs}, g, at::kLong);
  return (at::rand({spec.num_envs, 1}, g) * 4 - 2).to(at::kFloat);
}
}  // namespace

TEST_CASE("every classic environment is registered with Gymnasium's limits", "[env]") {
  CHECK(make_env("CartPole-v1")->spec().max_episode_steps == 500);
  CHECK(make_env("Pendulum-v1")->spec().max_episode_steps == 200);
  CHECK(make_env("Acrobot-v1")->spec().max_episode_steps == 500);
  CHECK(make_env("MountainCarContinuous-v0")->spec().max_episode_steps == 999);
  CHECK(make_env("{type: CartPole-v1, max_episode_steps: 400}")->spec().max_episode_steps == 400);
  auto cp = make_env("CartPole-v1")->spec();
  CHECK(cp.action_space.is_discrete());
  CHECK(cp.action_space.n == 2);
  CHECK(cp.action_forces == std::vector<double>{-10, 10});
  CHECK(cp.observation_space.str() == "Box(4, Float)");
  CHECK(make_env("Acrobot-v1")->spec().action_forces == std::vector<double>{-1, 0, 1});
  auto pd = make_env("Pendulum-v1")->spec();
  CHECK(pd.action_space.low == std::vector<double>{-2});
  CHECK(pd.coordinates.names == std::vector<std::string>{"theta"});
  CHECK(pd.coordinates.is_angle == std::vector<bool>{true});
}

TEST_CASE("same seed, same episodes; sub-environment i behaves as a single env seeded seed+i", "[env][seeding]") {
  for (const auto& e : classic_envs()) {
    CAPTURE(e.id);
    auto a = make_env("{type: " + e.id + ", num_envs: 3}");
    auto b = make_env("{type: " + e.id + ", num_envs: 3}");
    auto single = make_env("{type: " + e.id + ", num_envs: 1}");
    auto ra = a->reset(7), rb = b->reset(7);
    single->reset(9);
    CHECK(at::equal(ra.observation, rb.observation));
    auto ga = at::make_generator<at::CPUGeneratorImpl>(1);
    for (int t = 0; t < 300; ++t) {
      auto act = random_actions(a->spec(), ga);
      auto sa = a->step(act);
      auto sb = b->step(act);
      auto ss = single->step(act.narrow(0, 2, 1));
      REQUIRE(at::equal(sa.observation, sb.observation));
      REQUIRE(at::equal(sa.reward, sb.reward));
      REQUIRE(at::equal(sa.observation[2], ss.observation[0]));
      REQUIRE(sa.reward[2].item<double>() == ss.reward[0].item<double>());
    }
  }
}

TEST_CASE("time limits truncate, finished sub-environments auto-reset in the same step", "[env]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 2, max_episode_steps: 5}");
  env->reset(0);
  auto zero = at::zeros({2, 1}, at::kFloat);
  double total = 0;
  for (int t = 1; t <= 5; ++t) {
    auto r = env->step(zero);
    total += r.reward[0].item<double>();
    if (t < 5) {
      CHECK_FALSE(r.truncated.any().item<bool>());
      continue;
    }
    CHECK(r.truncated.all().item<bool>());
    CHECK_FALSE(r.terminated.any().item<bool>());
    CHECK(r.episode_length[0].item<std::int64_t>() == 5);
    CHECK(r.episode_return[0].item<double>() == Approx(total).epsilon(1e-12));
    // The final observation is the last one of the old episode; the observation is a new start.
    CHECK_FALSE(at::equal(r.final_observation, r.observation));
    CHECK(physical(*env).progress().elapsed_steps.sum().item<std::int64_t>() == 0);
  }
}

TEST_CASE("CartPole terminates, pays 1 on the terminal step, and resets", "[env]") {
  auto env = make_env("{type: CartPole-v1, num_envs: 1}");
  env->reset(3);
  auto push = at::ones({1}, at::kLong);
  bool terminated = false;
  for (int t = 0; t < 200 && !terminated; ++t) {
    auto r = env->step(push);
    CHECK(r.reward[0].item<double>() == 1.0);
    terminated = r.terminated[0].item<bool>();
    if (terminated) {
      CHECK(std::abs(r.final_observation[0][2].item<float>()) > 0.2);
      CHECK(std::abs(r.observation[0][2].item<float>()) <= 0.05);
      CHECK(r.episode_length[0].item<std::int64_t>() == t + 1);
    }
  }
  CHECK(terminated);
}

TEST_CASE("the generalized layout returns (q, q̇) as the simulator keeps them", "[env]") {
  auto env = make_env("{type: CartPole-v1, num_envs: 2, observation: generalized}");
  auto r = env->reset(1);
  CHECK(env->spec().observation_names == std::vector<std::string>{"x", "theta", "x_dot", "theta_dot"});
  CHECK(at::equal(r.observation, physical(*env).state().to(at::kFloat)));
  auto pend = make_env("{type: Pendulum-v1, num_envs: 1, observation: generalized}");
  pend->reset(0);
  // Spin the pendulum: θ is never wrapped.
  physical(*pend).set_state(matrix({{3.0, 8.0}}));
  StepResult s;
  for (int t = 0; t < 40; ++t) s = pend->step(at::full({1, 1}, 2.0f));
  CHECK(s.observation[0][0].item<float>() > 6.3f);
  CHECK(pend->spec().observation_space.high[0] == HUGE_VAL);
}

TEST_CASE("bad actions are rejected with the environment's name", "[env]") {
  auto env = make_env("{type: CartPole-v1, num_envs: 2}");
  env->reset(0);
  CHECK_THROWS_WITH(env->step(at::zeros({3}, at::kLong)), Catch::Matchers::Contains("CartPole-v1"));
  CHECK_THROWS_WITH(env->step(at::full({2}, 2, at::kLong)), Catch::Matchers::Contains("outside Discrete(2)"));
  CHECK_THROWS(env->step(at::zeros({2}, at::kFloat)));
  auto p = make_env("{type: Pendulum-v1, num_envs: 2}");
  p->reset(0);
  CHECK_NOTHROW(p->step(at::zeros({2}, at::kDouble)));  // converted
}

TEST_CASE("an environment continues exactly after save and load", "[env][checkpoint]") {
  for (const auto& e : classic_envs()) {
    CAPTURE(e.id);
    auto a = make_env("{type: " + e.id + ", num_envs: 4, max_episode_steps: 30}");
    auto b = make_env("{type: " + e.id + ", num_envs: 4, max_episode_steps: 30}");
    a->reset(5);
    auto g = at::make_generator<at::CPUGeneratorImpl>(3);
    for (int t = 0; t < 45; ++t) a->step(random_actions(a->spec(), g));
    TensorMap saved;
    a->save(saved, "env.");
    b->load(saved, "env.");
    for (int t = 0; t < 60; ++t) {
      auto act = random_actions(a->spec(), g);
      auto ra = a->step(act), rb = b->step(act);
      REQUIRE(at::equal(ra.observation, rb.observation));
      REQUIRE(at::equal(ra.reward, rb.reward));
      REQUIRE(at::equal(ra.truncated, rb.truncated));
    }
  }
}
