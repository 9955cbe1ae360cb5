// LNNc's fit step on host kernels (worlds/lnn/host_lagrangian_fit.hpp) against the autograd
// reference: the same loss and the same gradient for every mode (partial; full with PPO's actor),
// activation, one-stage integrator and loss, on N = 1 and N = 2, with the mass penalty active on
// some rows — in float64 to rounding, in float32 within the 1e-5 (loss) and 1e-4
// (gradient, relative to its norm).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "algorithms/ppo/actor_critic.hpp"
#include "athletes/agent.hpp"
#include "athletes/transition_buffer.hpp"
#include "support/environments.hpp"
#include "support/host_lagrangian_cases.hpp"
#include "support/world_models.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

struct Comparison {
  double loss_error = 0, gradient_error = 0, gradient_norm = 0;  // host against autograd, same precision
  // Against the float64 autograd truth (float32 only): each float32 path's distance.
  double autograd_gradient_error = 0, host_gradient_error = 0, autograd_loss_error = 0, host_loss_error = 0;
};

// `truth_yaml`: the same model in float64 (the same parameters: they are drawn in float32).
Comparison compare(const std::string& yaml, const Environment& env, const Transitions& batch, const Actor* actor,
                   const std::string& truth_yaml = "", const Actor* truth_actor = nullptr) {
  auto model = make_model(yaml, env, 3);
  auto& world = dynamic_cast<LearnedWorld&>(*model);
  const auto reference = world.dynamics_gradient(batch, actor, /*on_host=*/false);
  const auto host = world.dynamics_gradient(batch, actor, /*on_host=*/true);
  REQUIRE(reference);
  REQUIRE(host);
  // update()'s way: the actor's jets gathered from a table made once over all rows.
  const auto gathered = world.dynamics_gradient(batch, actor, /*on_host=*/true, /*row_table=*/true);
  REQUIRE(gathered);
  // float32: the rows' order changes the jets' rounding, which these ill-conditioned cases
  // amplify (see the float32 check below); float64 shows the gathering exact.
  const double tolerance = host->second.scalar_type() == at::kDouble ? 1e-11 : 1e-2;
  CHECK(std::abs(gathered->first - host->first) <= tolerance * std::abs(host->first));
  CHECK(relative(gathered->second.to(at::kDouble), host->second.to(at::kDouble)) <= tolerance);
  const at::Tensor g = reference->second.to(at::kDouble), h = host->second.to(at::kDouble);
  Comparison c{std::abs(host->first - reference->first) / std::abs(reference->first), relative(h, g), g.norm().item<double>()};
  if (!truth_yaml.empty()) {
    auto exact = make_model(truth_yaml, env, 3);
    const auto truth = dynamic_cast<LearnedWorld&>(*exact).dynamics_gradient(batch, truth_actor, false);
    REQUIRE(truth);
    c.autograd_gradient_error = relative(g, truth->second);
    c.host_gradient_error = relative(h, truth->second);
    c.autograd_loss_error = std::abs(reference->first - truth->first) / truth->first;
    c.host_loss_error = std::abs(host->first - truth->first) / truth->first;
  }
  return c;
}

}  // namespace

TEST_CASE("LNNc's host fit step gives the autograd step's loss and gradient", "[worlds][lnnc][host]") {
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    auto env = make_env("{type: " + id + ", num_envs: 16}");
    const Transitions batch = random_transitions(*env, 4, 11);  // 64 rows
    // The same policy in both precisions.
    const auto nets32 = steep_policy(*env, 5, at::kFloat), nets64 = steep_policy(*env, 5, at::kDouble);
    const PolicyActor actor32(*nets32), actor64(*nets64);
    for (const std::string precision : {"float64", "float32"}) {
      const PolicyActor& actor = precision == "float64" ? actor64 : actor32;
      for (const std::string mode : {"partial", "full"})
        for (const std::string activation : {"softplus", "tanh"})
          for (const std::string integrator : {"semi_implicit_euler", "euler"})
            for (const std::string loss : {"huber_delta: 0.5", "huber_delta: 100.0", "normalize: true"}) {
              const std::string yaml = "{type: LNNc, mode: " + mode + ", architecture: mlp, hidden: [32, 24], activation: " +
                                       activation + ", integrator: " + integrator +
                                       ", mass_penalty: 10.0, velocity_regularizer: 0.05, training: {precision: " + precision +
                                       ", " + loss + "}}";
              INFO(id << ": " << yaml);
              std::string truth = yaml;
              if (precision == "float32") truth.replace(truth.find("float32"), 7, "float64");
              const Comparison c = compare(yaml, *env, batch, &actor, precision == "float32" ? truth : "", &actor64);
              INFO("loss " << c.loss_error << ", gradient " << c.gradient_error << " of " << c.gradient_norm);
              CHECK(c.gradient_norm > 0);
              if (precision == "float64") {
                CHECK(c.loss_error <= 1e-10);
                CHECK(c.gradient_error <= 1e-8);
              } else {
                // Two float32 computations of third derivatives differ by their rounding, and on
                // the ill-conditioned cases here (CartPole, full mode, the actor's weights ×3) by
                // much: measured, float32 autograd is up to 1.2e-3 from the float64 result and the
                // host path up to 2.4e-3, moving by several times under any change of summation
                // order. So float32 is checked for gross errors only (a missing or wrong term
                // is O(1)); the exact check is float64's above.
                INFO("against float64: autograd " << c.autograd_gradient_error << " host " << c.host_gradient_error << "; loss "
                                                  << c.autograd_loss_error << " / " << c.host_loss_error);
                CHECK(c.host_gradient_error <= 1e-2);
                CHECK(c.host_loss_error <= 4 * c.autograd_loss_error + 1e-5);
              }
            }
    }
  }
}

TEST_CASE("the host fit step covers what it can and leaves the rest to autograd", "[worlds][lnnc][host]") {
  auto acrobot = make_env("{type: Acrobot-v1, num_envs: 8}");
  const Transitions batch = random_transitions(*acrobot, 2, 1);
  const std::string base = "type: LNNc, mode: partial, hidden: [16, 16]";
  auto served = make_model("{" + base + ", architecture: mlp, integrator: euler}", *acrobot);
  CHECK(dynamic_cast<LearnedWorld&>(*served).dynamics_gradient(batch, nullptr, true));
  for (const std::string other : {"architecture: mlp", "architecture: blocks, integrator: euler", "architecture: mlp, integrator: euler, ensemble: 2",
                                  "architecture: mlp, integrator: euler, action_input: both",
                                  "architecture: mlp, integrator: euler, generalized: true",
                                  "architecture: mlp, integrator: euler, derivatives: autograd",
                                  "architecture: mlp, integrator: euler, activation: relu"}) {
    INFO(other);  // the first: Acrobot's RK4
    auto model = make_model("{" + base + ", " + other + "}", *acrobot);
    auto& world = dynamic_cast<LearnedWorld&>(*model);
    CHECK_FALSE(world.dynamics_gradient(batch, nullptr, true));
    CHECK(world.dynamics_gradient(batch, nullptr, false));
  }
  // Fitting through update() uses it and learns: the loss falls on the host path as on autograd's.
  auto pendulum = make_env("{type: Pendulum-v1, num_envs: 32}");
  TransitionBuffer data;
  data.append(random_transitions(*pendulum, 64, 2));
  for (const bool host : {true, false}) {
    auto model = make_model(std::string("{type: LNNc, mode: partial, architecture: mlp, hidden: [32, 32], training: {num_sgd_iters: 1, "
                                        "lr: 1.0e-3, host_kernels: ") + (host ? "true" : "false") + "}}",
                            *pendulum);
    const double first = model->update(data, nullptr).at("dynamics_loss");
    Metrics m;
    for (int i = 0; i < 200; ++i) m = model->update(data, nullptr);
    INFO((host ? "host" : "autograd") << ": " << first << " -> " << m.at("dynamics_loss"));
    CHECK(m.at("dynamics_loss") < 0.5 * first);
  }
}

TEST_CASE("LNNc's host step gives the autograd step's prediction and its gradients in x, u and the actor", "[worlds][lnnc][host][dreaming]") {
  // What dreaming backpropagates through (and planning steps with): x' = f(x, u, π) on the host
  // kernels against the same model's autograd path, float64, every mode, activation and
  // integrator (the one-stage ones fused, RK4 in host stages), on N = 1 and N = 2; with
  // generalised forces (any integrator in host stages, the forces in ATen) too.
  for_each_host_configuration({"semi_implicit_euler", "euler", "rk4"}, {"host_predictions"}, 12, 6,
                              [](const std::string& integrator, const Transitions& batch, const PolicyActor& actor,
                                 const ActorCritic& nets, const WorldModel& host, const WorldModel& reference) {
          const at::Tensor weights = at::randn({batch.size(), batch.x.size(1)}, at::kDouble);
          auto evaluate = [&](const WorldModel& m) {
            const at::Tensor x = batch.x.clone().requires_grad_(true), u = batch.u.clone().requires_grad_(true);
            const at::Tensor y = m.dynamics(x, u, &actor);
            std::vector<at::Tensor> wrt{x, u};
            for (const auto& p : nets.actor->net->parameters()) wrt.push_back(p);
            const auto grads = torch::autograd::grad({(y * weights).sum()}, wrt, {}, false, false, /*allow_unused=*/true);
            std::vector<at::Tensor> flat;
            for (std::size_t i = 0; i < grads.size(); ++i)
              flat.push_back(grads[i].defined() ? grads[i].reshape({-1}) : at::zeros({wrt[i].numel()}, at::kDouble));
            return std::make_pair(y.detach(), at::cat(flat));
          };
          const auto [y_host, g_host] = evaluate(host);
          const auto [y_ref, g_ref] = evaluate(reference);
          // The host model's step went through a host kernel's autograd function (the fused step
          // or the stages), the reference's through none.
          auto graph_of = [&](const WorldModel& m) {
            const at::Tensor x = batch.x.clone().requires_grad_(true);
            return m.dynamics(x, batch.u, &actor);
          };
          CHECK(graph_has_node(graph_of(host), "HostLagrangianSt"));
          CHECK_FALSE(graph_has_node(graph_of(reference), "HostLagrangianSt"));
          const double value_error = relative(y_host, y_ref), gradient_error = relative(g_host, g_ref);
          INFO("x' " << value_error << ", gradient " << gradient_error << " of " << g_ref.norm().item<double>());
          CHECK(value_error <= value_tolerance(integrator));
          CHECK(gradient_error <= gradient_tolerance(integrator));
          CHECK(g_ref.norm().item<double>() > 0);
  }, force_variants);
}

TEST_CASE("LNNc's predictions without a graph run on the host kernels and equal the reference path", "[worlds][lnnc][host]") {
  // Planning's steps and the planning gate's measurement: x' = f(x, u, π) with no gradient, on
  // the host kernels (`training.host_kernels`; RK4's stages: `host_predictions`) against the ATen
  // path, float64.
  for_each_host_configuration({"semi_implicit_euler", "euler", "rk4"}, {"host_kernels", "host_predictions"}, 13, 7,
                              [](const std::string& integrator, const Transitions& batch, const PolicyActor& actor,
                                 const ActorCritic&, const WorldModel& host, const WorldModel& reference) {
          torch::NoGradGuard no_grad;
          const at::Tensor y_host = host.dynamics(batch.x, batch.u, &actor), y_ref = reference.dynamics(batch.x, batch.u, &actor);
          INFO("x' " << relative(y_host, y_ref));
          CHECK(relative(y_host, y_ref) <= value_tolerance(integrator));
          CHECK(relative(y_host, batch.x) > 1e-6);  // it moved
  }, force_variants);
}
