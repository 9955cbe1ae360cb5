#pragma once
// What the tests of LNNc's host kernels against its reference path share: the comparison, a
// steep policy whose derivatives matter inside a full-mode Lagrangian, and the configurations.
#include <catch2/catch.hpp>
#include <torch/csrc/autograd/function.h>
#include <torch/utils.h>

#include <memory>
#include <set>
#include <string>
#include <vector>

#include "algorithms/ppo/actor_critic.hpp"
#include "athletes/agent.hpp"
#include "support/environments.hpp"
#include "support/world_models.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/random_transitions.hpp"

namespace athletes::testing {

// Float64 tolerances of the host paths against the reference: RK4's stages amplify rounding by
// the random models' conditioning. Measured on these cases: two exact reference methods (closed-
// form and autograd Hessians) differ by up to 3.2e-8 in x' after an RK4 step, the host stages
// from the closed form by up to 6.3e-9; after a one-stage step all three agree to 1e-10.
inline double value_tolerance(const std::string& integrator) { return integrator == "rk4" ? 1e-7 : 1e-10; }
inline double gradient_tolerance(const std::string& integrator) { return integrator == "rk4" ? 1e-6 : 1e-9; }

inline double relative(const at::Tensor& a, const at::Tensor& b) { return ((a - b).norm() / b.norm()).item<double>(); }

// Whether y's autograd graph has a node whose name contains `name` (which path computed y).
inline bool graph_has_node(const at::Tensor& y, const std::string& name) {
  std::vector<torch::autograd::Node*> open{y.grad_fn().get()};
  std::set<torch::autograd::Node*> seen;
  while (!open.empty()) {
    torch::autograd::Node* node = open.back();
    open.pop_back();
    if (!node || !seen.insert(node).second) continue;
    if (node->name().find(name) != std::string::npos) return true;
    for (const auto& edge : node->next_edges()) open.push_back(edge.function.get());
  }
  return false;
}

// PPO's networks drawn from `seed`, the actor in `dtype` with its weights ×3, so that its
// derivatives matter inside a full-mode Lagrangian.
inline std::unique_ptr<ActorCritic> steep_policy(const Environment& env, std::uint64_t seed, at::ScalarType dtype) {
  torch::manual_seed(seed);
  auto nets = std::make_unique<ActorCritic>(PPO::Config{}, env.spec(), at::kCPU, physics_of(env));
  nets->actor->to(dtype);
  torch::NoGradGuard no_grad;
  for (auto& p : nets->actor->parameters()) p.mul_(3.0);
  return nets;
}

// The generalised forces the host stages add (LNNc's `action_input: both`, `generalized`): none,
// each, both.
inline const std::vector<std::string> force_variants{"", ", action_input: both", ", generalized: true", ", action_input: both, generalized: true"};

// Every configuration the host kernels serve (partial and full mode, softplus and tanh) with
// each of `integrators` and of `variants` (extra keys of the model) on N = 1 and N = 2, float64:
// `check` gets the integrator, a 64-row batch, the actor and two models fitted to the batch's
// normalisation that differ only in the `training` switches (all true: host, all false: the
// reference path).
template <class Check>
void for_each_host_configuration(const std::vector<std::string>& integrators, const std::vector<std::string>& switches,
                                 std::uint64_t data_seed, std::uint64_t policy_seed, Check check,
                                 const std::vector<std::string>& variants = {""}) {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    auto env = make_env("{type: " + id + ", num_envs: 16}");
    const Transitions batch = random_transitions(*env, 4, data_seed);  // 64 rows
    const auto nets = steep_policy(*env, policy_seed, at::kDouble);
    const PolicyActor actor(*nets);
    for (const std::string mode : {"partial", "full"})
      for (const std::string activation : {"softplus", "tanh"})
        for (const std::string& integrator : integrators)
          for (const std::string& variant : variants) {
            const std::string common = "{type: LNNc, mode: " + mode + ", architecture: mlp, hidden: [32, 24], activation: " + activation +
                                       ", integrator: " + integrator + variant + ", velocity_regularizer: 0.05, training: {precision: float64";
            INFO(id << ": " << common);
            auto with = [&](const std::string& value) {
              std::string yaml = common;
              for (const std::string& key : switches) yaml += ", " + key + ": " + value;
              return make_model(yaml + "}}", *env, 3);
            };
            auto host = with("true"), reference = with("false");
            for (auto* m : {&host, &reference}) REQUIRE(dynamic_cast<LearnedWorld&>(**m).dynamics_gradient(batch, &actor, false));
            check(integrator, batch, actor, *nets, *host, *reference);
          }
  }
}

}  // namespace athletes::testing
