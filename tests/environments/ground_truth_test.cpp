// One definition of the physics serves the real step (doubles) and GroundTruth (tensors).
#include <catch2/catch.hpp>

#include <ATen/ATen.h>

#include "athletes/physics.hpp"
#include "support/csv.hpp"
#include "support/environments.hpp"
#include "support/tensors.hpp"
#include "worlds/ground_truth/ground_truth.hpp"

using namespace athletes;
using namespace athletes::testing;

TEST_CASE("GroundTruth reproduces every golden one-step case", "[env][ground_truth]") {
  for (const auto& e : classic_envs()) {
    CAPTURE(e.id);
    auto env = make_env(e.id);
    auto physics = physics_of(*env);
    REQUIRE(physics);
    GroundTruth model(physics);
    const auto csv = read_csv(golden("setstate_" + e.tag + ".csv"));
    const auto& names = env->spec().state_names;
    const auto n = static_cast<std::int64_t>(csv.rows.size()), d = static_cast<std::int64_t>(names.size());
    at::Tensor x = at::empty({n, d}, at::kDouble), want = at::empty({n, d}, at::kDouble);
    at::Tensor action = env->spec().action_space.is_discrete() ? at::empty({n}, at::kLong) : at::empty({n, 1}, at::kFloat);
    at::Tensor reward = at::empty({n}, at::kDouble), terminated = at::empty({n}, at::kBool);
    std::vector<bool> already(static_cast<std::size_t>(n), false);
    for (std::int64_t r = 0; r < n; ++r) {
      for (std::int64_t k = 0; k < d; ++k) {
        x[r][k] = csv.num(r, "s_" + names[k]);
        want[r][k] = csv.num(r, "ns_" + names[k]);
      }
      if (env->spec().action_space.is_discrete()) action[r] = static_cast<std::int64_t>(csv.num(r, "action"));
      else action[r][0] = static_cast<float>(csv.num(r, "action"));
      reward[r] = csv.num(r, "reward");
      terminated[r] = csv.num(r, "terminated") == 1;
      if (e.tag == "cartpole") already[r] = csv.num(r, "already_terminated") == 1;
    }
    const at::Tensor u = physics->physical_input(action);
    const at::Tensor got = model.dynamics(x, u, nullptr);
    // MountainCarContinuous stores its state as float32 after each step; GroundTruth stays float64.
    const double tol = e.tag == "mountaincarcontinuous" ? 1e-7 : 1e-12;
    const double err = ((got - want).abs() / want.abs().clamp_min(1.0)).max().item<double>();
    INFO("max relative error " << err);
    CHECK(err <= tol);
    const at::Tensor got_reward = model.reward(x, u, got);
    for (std::int64_t r = 0; r < n; ++r) {
      if (already[static_cast<std::size_t>(r)]) continue;  // Gymnasium pays 0 for stepping on after termination
      CHECK(got_reward[r].item<double>() == Approx(reward[r].item<double>()).margin(1e-6).epsilon(1e-12));
    }
    CHECK(at::equal(model.continues(got) == 0, terminated));
  }
}

TEST_CASE("GroundTruth is differentiable in state and input", "[env][ground_truth]") {
  auto physics = physics_of(*make_env("CartPole-v1"));
  GroundTruth model(physics);
  auto x = matrix({{0.3, 0.7, -0.4, 1.3}}).requires_grad_(true);
  auto u = matrix({{3.0}}).requires_grad_(true);
  auto acc = physics->accelerations(x, u);
  // The fact sheet's check of the orientation of C: Gymnasium's (ẍ, θ̈) at this point with F = 3.
  CHECK(acc[0][0].item<double>() == Approx(2.5492).epsilon(1e-4));
  CHECK(acc[0][1].item<double>() == Approx(6.5454).epsilon(1e-4));
  auto next = model.dynamics(x, u, nullptr);
  next.sum().backward();
  CHECK(u.grad().abs().item<double>() > 0);
  CHECK(x.grad().abs().sum().item<double>() > 0);
}
