// LNNc's full mode with the real policy (thesis §3.1.3, Fig. 3.1): the closed-form (jet) path
// through PPO's actor equals autograd of L̃(q, q̇) = L(q, q̇, A(q, q̇)) in float64, and every
// consumer of the model — planning rollouts through the collector in particular — evaluates the
// full-mode dynamics the model is fitted with, never silently the partial one.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "algorithms/ppo/actor_critic.hpp"
#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/collector.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "environments/surrogate/surrogate_environment.hpp"
#include "support/environments.hpp"
#include "support/jets.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

BuildContext context_for(const Environment& env, std::uint64_t seed) {
  BuildContext ctx;
  ctx.logger = logger();
  ctx.seed = seed;
  ctx.env = std::make_shared<EnvironmentSpec>(env.spec());
  ctx.physics = physics_of(env);
  return ctx;
}

std::shared_ptr<WorldModel> make_model(const std::string& yaml, const Environment& env, std::uint64_t seed = 0) {
  BuildContext ctx = context_for(env, seed);
  return Spec<WorldModel>::from_node(config::parse_yaml(yaml, "<test>"), "world_model").build(ctx);
}

std::unique_ptr<Agent> make_agent(const std::string& yaml, const Environment& env, std::uint64_t seed = 0) {
  BuildContext ctx = context_for(env, seed);
  return Spec<Agent>::from_node(config::parse_yaml(yaml, "<test>"), "agent").build(ctx);
}

double max_relative(const at::Tensor& a, const at::Tensor& b) { return ((a - b).abs().max() / b.abs().max()).item<double>(); }

}  // namespace

TEST_CASE("full mode with PPO's actor: closed-form q̈ equals autograd of L(q, q̇, A(q, q̇)) in float64", "[lagrangian][full]") {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const auto& spec = env->spec();
    const std::int64_t N = static_cast<std::int64_t>(spec.coordinates.size());
    // The policy in float64, with weights large enough that its derivatives matter.
    PPO::Config ppo;
    ActorCritic nets(ppo, spec, at::kCPU, physics_of(*env));
    nets.actor->to(at::kDouble);
    {
      torch::NoGradGuard no_grad;
      for (auto& p : nets.actor->parameters()) p.mul_(3.0);
    }
    const PolicyActor actor(nets);
    const std::string common = "mode: full, integrator: euler, architecture: mlp, hidden: [32, 32], training: {precision: float64}";
    auto closed = make_model("{type: LNNc, " + common + "}", *env);
    auto autograd = make_model("{type: LNNc, derivatives: autograd, " + common + "}", *env);
    auto partial = make_model("{type: LNNc, mode: partial, integrator: euler, architecture: mlp, hidden: [32, 32], training: {precision: float64}}", *env);
    const Transitions data = random_transitions(*env, 4, 5);  // 32 states, random recorded actions
    const double dt = spec.dt;
    auto qddot = [&](const WorldModel& m, const Actor* a) {
      return (m.dynamics(data.x, data.u, a).narrow(1, N, N) - data.x.narrow(1, N, N)) / dt;
    };
    const at::Tensor by_jets = qddot(*closed, &actor), by_autograd = qddot(*autograd, &actor);
    INFO("closed form vs autograd " << max_relative(by_jets, by_autograd));
    CHECK(max_relative(by_jets, by_autograd) <= 1e-6);
    // The actor's derivatives matter: the partial model with the same parameters differs.
    const at::Tensor partial_qddot = qddot(*partial, nullptr);
    INFO("full vs partial " << max_relative(partial_qddot, by_autograd));
    CHECK(max_relative(partial_qddot, by_autograd) > 1e-3);
  }
}

TEST_CASE("a full-mode LNNc refuses to predict without the acting policy", "[lagrangian][full]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 4}");
  auto model = make_model("{type: LNNc, mode: full}", *env);
  const Transitions data = random_transitions(*env, 2, 1);
  CHECK_THROWS_WITH(model->dynamics(data.x, data.u, nullptr), Catch::Contains("needs the acting policy"));
  TransitionBuffer buffer;
  buffer.append(data);
  CHECK_THROWS_WITH(model->update(buffer, nullptr), Catch::Contains("needs the acting policy"));
}

TEST_CASE("planning rollouts through the collector step a full-mode surrogate with the agent's actor", "[dyna][full]") {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1"}) {
    INFO(id);
    // PPO initialises its networks from the global generator (a run seeds it first: training.cpp);
    // unseeded, the actor and with it the gap between full and partial changed from run to run.
    at::manual_seed(0);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    auto agent = make_agent("{type: PPO}", *env);
    const std::string common = "integrator: euler, architecture: mlp, hidden: [32, 32], training: {precision: float64}";
    auto full = make_model("{type: LNNc, mode: full, " + common + "}", *env);
    auto partial = make_model("{type: LNNc, mode: partial, " + common + "}", *env);  // the same parameters
    SurrogateEnvironment::Options options;
    options.borrow = Borrowing{false, false, true, false};
    SurrogateEnvironment surrogate(full, env->spec(), physics_of(*env), options);
    const Transitions data = random_transitions(*env, 4, 3);
    surrogate.set_start_states(data.x);
    Collector planner(surrogate, 3, at::kCPU);
    planner.start(surrogate.reset(7), *agent);
    while (!planner.rollout().full()) planner.step(*agent);
    const Rollout& r = planner.rollout();
    const std::int64_t T = r.size(), B = r.envs();
    const at::Tensor x = r.states.narrow(0, 0, T).reshape({T * B, -1});
    const at::Tensor next = r.next_states.narrow(0, 0, T).reshape({T * B, -1});
    const at::Tensor applied = r.applied_actions.narrow(0, 0, T);
    const at::Tensor u = physical_input(env->spec(), env->spec().action_space.is_discrete() ? applied.reshape({T * B}) : applied.reshape({T * B, -1}));
    torch::NoGradGuard no_grad;
    const at::Tensor with_actor = full->dynamics(x, u, agent->actor()).to(at::kDouble);
    const at::Tensor without = partial->dynamics(x, u, nullptr).to(at::kDouble);
    INFO("recorded vs full " << max_relative(next, with_actor) << ", vs partial " << max_relative(next, without));
    // (PPO's actor computes in float32; batched differently here, its derivatives round differently.)
    CHECK(max_relative(next, with_actor) <= 1e-6);
    CHECK(max_relative(next, without) > 1e-3);
    // Stepped by hand without anyone handing it a policy, the surrogate refuses.
    surrogate.set_acting_policy(nullptr);
    CHECK_THROWS_WITH(surrogate.step(r.pending_applied_action), Catch::Contains("needs the acting policy"));
  }
}

namespace {

double relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-300)).item<double>();
}

// PPO's default networks for `env` with the actor in float64 and its parameters scaled by
// `steepness`.
std::unique_ptr<ActorCritic> float64_nets(const Environment& env, Activation activation, double steepness) {
  PPO::Config ppo;
  ppo.actor_activation = activation;
  auto nets = std::make_unique<ActorCritic>(ppo, env.spec(), at::kCPU, physics_of(env));
  nets->actor->to(at::kDouble);
  torch::NoGradGuard no_grad;
  for (auto& p : nets->actor->parameters()) p.mul_(steepness);
  return nets;
}

}  // namespace

TEST_CASE("the classic observations' jets equal autograd's derivatives", "[lagrangian][full][jets]") {
  at::manual_seed(3);
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1", "MountainCarContinuous-v0"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const auto physics = physics_of(*env);
    const std::int64_t D = 2 * static_cast<std::int64_t>(env->spec().coordinates.size());
    const Jet x = curved_jet(at::randn({16, D}, at::kDouble) * 2);
    const Jet closed = physics->observe_jet(x), reference = physics->Physics::observe_jet(x);
    CHECK(relative(closed.value, reference.value) <= 1e-14);
    CHECK(relative(closed.jacobian, reference.jacobian) <= 1e-12);
    CHECK(relative(closed.hessian_or_zeros(), reference.hessian_or_zeros()) <= 1e-12);
  }
}

TEST_CASE("PPO's Gaussian actor jet in closed form equals autograd's, values and parameter gradients", "[lagrangian][full][jets]") {
  at::manual_seed(4);
  for (const std::string id : {"Pendulum-v1", "MountainCarContinuous-v0", "InvertedPendulum-v4"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const auto& spec = env->spec();
    for (const Activation activation : {Activation::tanh, Activation::softplus, Activation::elu}) {
      INFO(config::name_of(activation));
      const auto owned = float64_nets(*env, activation, 3.0);  // steep
      ActorCritic& nets = *owned;
      const PolicyActor actor(nets);
      const std::int64_t D = 2 * static_cast<std::int64_t>(spec.coordinates.size());
      const at::Tensor z = at::randn({32, D}, at::kDouble).requires_grad_(true);
      const Jet x = curved_jet(z);
      {  // and the output scaled so that the Box clips the mean on some states, not all
        torch::NoGradGuard no_grad;
        const at::Tensor mean = nets.policy(nets.observe_states(x.value)).mean;
        const double high = spec.action_space.high[0];
        nets.actor->net->parameters()[nets.actor->net->parameters().size() - 2].mul_(high / mean.abs().median().item<double>());
        const double clipped = (nets.policy(nets.observe_states(x.value)).mean.abs() > high).to(at::kDouble).mean().item<double>();
        INFO("clipped " << clipped);
        REQUIRE(clipped > 0.1);
        REQUIRE(clipped < 0.9);
      }
      const Jet closed = actor.closed_form_jet(x), reference = actor.Actor::physical_input_jet(x);
      // The closed form is what full mode uses where it is the faster (at most two inputs), the
      // forward-over-reverse jet beyond.
      CHECK(relative(actor.physical_input_jet(x).hessian_or_zeros(), (D <= 2 ? closed : *actor.host_hessian_jet(x)).hessian_or_zeros()) == 0);
      INFO("value " << relative(closed.value, reference.value) << " jacobian " << relative(closed.jacobian, reference.jacobian)
                    << " hessian " << relative(closed.hessian_or_zeros(), reference.hessian_or_zeros()));
      CHECK(relative(closed.value, reference.value) <= 1e-13);
      CHECK(relative(closed.jacobian, reference.jacobian) <= 1e-11);
      CHECK(relative(closed.hessian_or_zeros(), reference.hessian_or_zeros()) <= 1e-10);
      // Both stay differentiable in the actor's parameters and in z, to the same gradient.
      const at::Tensor wv = at::randn_like(closed.value), wj = at::randn_like(closed.jacobian), wh = at::randn_like(reference.hessian);
      auto gradient = [&](const Jet& j) {
        const at::Tensor s = (j.value * wv).sum() + (j.jacobian * wj).sum() + (j.hessian_or_zeros() * wh).sum();
        std::vector<at::Tensor> wrt = nets.actor->net->parameters();
        wrt.push_back(z);
        return at::cat([&] {
          std::vector<at::Tensor> flat;
          for (auto& g : torch::autograd::grad({s}, wrt, {}, true)) flat.push_back(g.reshape({-1}));
          return flat;
        }());
      };
      const double g = relative(gradient(closed), gradient(reference));
      INFO("gradient " << g);
      CHECK(g <= 1e-10);
    }
  }
}

TEST_CASE("PPO's actor jets beyond two inputs and Categorical run forward-over-reverse on the host, as autograd's", "[lagrangian][full][jets]") {
  at::manual_seed(5);
  for (const std::string id : {"CartPole-v1", "Acrobot-v1", "InvertedPendulum-v4", "Pendulum-v1"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const auto& spec = env->spec();
    for (const Activation activation : {Activation::tanh, Activation::softplus}) {
      INFO(config::name_of(activation));
      // Steep, and the logits far from uniform; not so steep that a pre-activation passes
      // Softplus's threshold (20), beyond which autograd differentiates the linear branch and the
      // jets the smooth one (~1e-9 apart).
      const auto nets = float64_nets(*env, activation, 2.0);
      const PolicyActor actor(*nets);
      const std::int64_t D = 2 * static_cast<std::int64_t>(spec.coordinates.size());
      const at::Tensor z = at::randn({32, D}, at::kDouble).requires_grad_(true);
      const Jet x = curved_jet(z);
      const Jet reference = actor.Actor::physical_input_jet(x);
      if (spec.action_space.is_discrete() || D > 2) {  // dreaming's jet: the gradient in the actor and in z
        const Jet host = *actor.host_hessian_jet(x);
        const at::Tensor wv = at::randn_like(host.value), wj = at::randn_like(host.jacobian), wh = at::randn_like(host.hessian);
        auto gradient = [&](const Jet& j) {
          const at::Tensor s = (j.value * wv).sum() + (j.jacobian * wj).sum() + (j.hessian_or_zeros() * wh).sum();
          std::vector<at::Tensor> wrt = nets->actor->net->parameters();
          wrt.push_back(z);
          std::vector<at::Tensor> flat;
          for (auto& g : torch::autograd::grad({s}, wrt, {}, true)) flat.push_back(g.reshape({-1}));
          return at::cat(flat);
        };
        const double g = relative(gradient(host), gradient(reference));
        INFO("gradient " << g);
        CHECK(g <= 1e-10);
      }
      torch::NoGradGuard no_grad;  // the fit's and planning's jet
      const Jet used = actor.physical_input_jet(x);
      if (spec.action_space.is_discrete() || D > 2) {
        const std::optional<Jet> host = actor.host_hessian_jet(x);
        REQUIRE(host);
        CHECK(relative(used.hessian_or_zeros(), host->hessian) == 0);  // what full mode uses without a gradient
      } else {
        CHECK(relative(used.hessian_or_zeros(), actor.closed_form_jet(x).hessian_or_zeros()) == 0);
      }
      INFO("value " << relative(used.value, reference.value) << " jacobian " << relative(used.jacobian, reference.jacobian)
                    << " hessian " << relative(used.hessian_or_zeros(), reference.hessian_or_zeros()));
      CHECK(relative(used.value, reference.value) <= 1e-13);
      CHECK(relative(used.jacobian, reference.jacobian) <= 1e-11);
      CHECK(relative(used.hessian_or_zeros(), reference.hessian_or_zeros()) <= 1e-10);
    }
  }
}

TEST_CASE("the policy at a state gives dreaming's action and the world model's actor jet there from one evaluation", "[lagrangian][full][jets][dreaming]") {
  at::manual_seed(5);
  for (const std::string id : {"Pendulum-v1", "CartPole-v1"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const auto owned = float64_nets(*env, Activation::tanh, 3.0);
    ActorCritic& nets = *owned;
    const PolicyActor actor(nets);
    const std::int64_t D = 2 * static_cast<std::int64_t>(env->spec().coordinates.size());
    const at::Tensor x = at::randn({48, D}, at::kDouble).requires_grad_(true), y = at::randn({48, D}, at::kDouble);
    const PolicyAtState at_x(actor, x);
    // The distribution is the policy's at x.
    const ActionDistribution d = at_x.distribution(), reference = nets.host_policy(nets.observe_states(x));
    if (nets.discrete) CHECK(at::equal(d.logits, reference.logits));
    else CHECK(relative(d.mean, reference.mean) <= 1e-13);
    // At x the jet is the policy's, differentiable in the parameters and x alike; elsewhere it is
    // the policy's own evaluation.
    auto flat = [&](const Jet& j) {
      const at::Tensor s = j.value.sum() + j.jacobian.sin().sum() + j.hessian_or_zeros().cos().sum();
      std::vector<at::Tensor> wrt = nets.actor->net->parameters();
      wrt.push_back(x);
      std::vector<at::Tensor> parts{j.value.reshape(-1), j.jacobian.reshape(-1), j.hessian_or_zeros().reshape(-1)};
      for (auto& g : torch::autograd::grad({s}, wrt, {}, true, false, /*allow_unused=*/true))
        if (g.defined()) parts.push_back(g.reshape(-1));
      return at::cat(parts);
    };
    CHECK(relative(flat(at_x.physical_input_jet(Jet::variable(x))), flat(actor.physical_input_jet(Jet::variable(x)))) <= 1e-12);
    const Jet elsewhere = at_x.physical_input_jet(Jet::variable(y)), own = actor.physical_input_jet(Jet::variable(y));
    CHECK(at::equal(elsewhere.value, own.value));
    CHECK(at::equal(elsewhere.jacobian, own.jacobian));
  }
}

TEST_CASE("world models say whether their dynamics take the actor's jet at the state", "[lagrangian][full][dreaming]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 8}");
  CHECK(make_model("{type: LNNc, mode: full, architecture: mlp}", *env)->takes_actor_jet());
  CHECK_FALSE(make_model("{type: LNNc, mode: partial, architecture: mlp}", *env)->takes_actor_jet());
  CHECK_FALSE(make_model("{type: LNNc, mode: full, architecture: mlp, derivatives: autograd}", *env)->takes_actor_jet());
  CHECK_FALSE(make_model("{type: LNNc, mode: full, architecture: mlp, action_input: force}", *env)->takes_actor_jet());
  CHECK_FALSE(make_model("{type: MLP}", *env)->takes_actor_jet());
}

TEST_CASE("imagined steps through the policy at each state give the gradient of the policy's own evaluations", "[lagrangian][full][dreaming]") {
  // Dreaming's computation (the action from the policy's mean plus noise, the world model's step
  // with the taken action and the actor's jet, the critic's value), two steps deep, in float64:
  // the actor's and the state's gradients with PolicyAtState equal those without it.
  at::manual_seed(6);
  auto env = make_env("{type: Pendulum-v1, num_envs: 8}");
  const auto owned = float64_nets(*env, Activation::tanh, 2.0);
  ActorCritic& nets = *owned;
  nets.critic->to(at::kDouble);
  const PolicyActor actor(nets);
  auto model = make_model("{type: LNNc, mode: full, architecture: mlp, hidden: [32, 32], training: {precision: float64}}", *env);
  const at::Tensor x0 = random_transitions(*env, 4, 9).x, noise = at::randn({2, x0.size(0), 1}, at::kDouble);
  auto gradient = [&](bool at_state) {
    const at::Tensor start = x0.clone().requires_grad_(true);
    at::Tensor x = start, total = at::zeros({x0.size(0)}, at::kDouble);
    for (int h = 0; h < 2; ++h) {
      std::optional<PolicyAtState> at_x;
      if (at_state) at_x.emplace(actor, x);
      const ActionDistribution d = at_state ? at_x->distribution() : nets.host_policy(nets.observe_states(x));
      const at::Tensor action = d.mean + 0.1 * noise[h];
      const Actor* inside = at_state ? static_cast<const Actor*>(&*at_x) : &actor;
      x = model->dynamics(x, nets.clip_to_box(action), inside);
      total = total + nets.host_value(nets.observe_states(x), nets.encode_action(action));
    }
    std::vector<at::Tensor> wrt = nets.actor->net->parameters();
    wrt.push_back(start);
    std::vector<at::Tensor> flat{total};
    for (auto& g : torch::autograd::grad({total.sum()}, wrt)) flat.push_back(g.reshape(-1));
    return at::cat(flat);
  };
  const at::Tensor with = gradient(true), without = gradient(false);
  INFO("relative difference " << relative(with, without));
  CHECK(relative(with, without) <= 1e-12);
  CHECK(without.abs().sum().item<double>() > 0);
}

TEST_CASE("with the actor's derivatives held constant the gradient reaches the actor through its action only",
          "[lagrangian][full][dreaming][guards]") {
  // One imagined step (Dreaming's computation, float64) with the actor inside the model wrapped in
  // ActorWithConstantDerivatives: the actor's gradient equals the one where the model is handed a
  // frozen copy of the actor (same numbers, no path to the parameters), and differs from the one
  // through the actor itself.
  at::manual_seed(8);
  auto env = make_env("{type: Pendulum-v1, num_envs: 8}");
  const auto owned = float64_nets(*env, Activation::tanh, 2.0), frozen_owned = float64_nets(*env, Activation::tanh, 2.0);
  ActorCritic& nets = *owned;
  {
    torch::NoGradGuard no_grad;
    const auto from = nets.actor->parameters(), to = frozen_owned->actor->parameters();
    for (std::size_t i = 0; i < from.size(); ++i) to[i].copy_(from[i]);
  }
  nets.critic->to(at::kDouble);
  const PolicyActor actor(nets), frozen(*frozen_owned);
  const ActorWithConstantDerivatives constant(actor);
  auto model = make_model("{type: LNNc, mode: full, architecture: mlp, hidden: [32, 32], training: {precision: float64}}", *env);
  const at::Tensor x0 = random_transitions(*env, 4, 9).x, noise = at::randn({x0.size(0), 1}, at::kDouble);
  auto gradient = [&](const Actor& inside) {
    const ActionDistribution d = nets.host_policy(nets.observe_states(x0));
    const at::Tensor action = d.mean + 0.1 * noise;
    const at::Tensor x = model->dynamics(x0, nets.clip_to_box(action), &inside);
    const at::Tensor total = nets.host_value(nets.observe_states(x), nets.encode_action(action));
    std::vector<at::Tensor> flat;
    for (auto& g : torch::autograd::grad({total.sum()}, nets.actor->net->parameters())) flat.push_back(g.reshape(-1));
    return at::cat(flat);
  };
  const at::Tensor held = gradient(constant), through_action = gradient(frozen), full = gradient(actor);
  INFO("held vs frozen " << relative(held, through_action) << ", held vs full " << relative(held, full));
  CHECK(relative(held, through_action) <= 1e-12);
  CHECK(relative(held, full) > 1e-4);
  // The values are the actor's own.
  const Jet a = actor.physical_input_jet(Jet::variable(x0)), c = constant.physical_input_jet(Jet::variable(x0));
  CHECK(at::equal(a.value, c.value));
  CHECK(at::equal(a.jacobian, c.jacobian));
  CHECK(c.value.requires_grad());
  CHECK_FALSE(c.jacobian.requires_grad());
}
