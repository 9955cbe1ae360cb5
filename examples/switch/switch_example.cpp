// Swapping real and surrogate environments mid-run, end to end (thesis §B.3.1):
//  1. fit a world model (LNNc, configs/agent/world_model/lnnc.yaml's settings) to random-action
//     Pendulum transitions;
//  2. run an agent through a SwitchEnvironment that alternates real and surrogate segments,
//     continuing from the current state at every switch;
//  3. at the end of each surrogate segment, report the model's error: the state it reached
//     against the simulator's state from the segment's start under the same inputs (and the
//     constant-velocity predictor's, as a yardstick).
// Exits non-zero if a switch loses the state or the model is no better than constant velocity.
//   switch_example [--quick]
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "environments/surrogate/switch_environment.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;

int main(int argc, char** argv) {
  apply_thread_count(1);
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  BuildContext ctx;
  ctx.logger = logger();
  auto build_env = [&] {
    return std::shared_ptr<Environment>(
        Spec<Environment>::from_node(config::parse_yaml("{type: Pendulum-v1, num_envs: 16}", "<example>"), "env").build(ctx));
  };
  // 1. The world model, fitted to random-action transitions of its own copy of the environment.
  auto data_env = build_env();
  TransitionBuffer data;
  data.append(random_transitions(*data_env, quick ? 400 : 1250, 1));
  BuildContext mctx = ctx.child("world_model");
  mctx.env = std::make_shared<EnvironmentSpec>(data_env->spec());
  mctx.physics = physics_of(*data_env);
  const std::string model_yaml = std::string("{type: LNNc, architecture: mlp, training: {num_sgd_iters: ") +
                                 (quick ? "1000" : "3000") + ", lr: 1.0e-3, weight_decay: 0.0}}";
  std::shared_ptr<WorldModel> model = Spec<WorldModel>::from_node(config::parse_yaml(model_yaml, "<example>"), "world_model").build(mctx);
  const Metrics fit = model->update(data, nullptr);
  std::printf("fitted %s to %lld transitions: loss %.4g\n", model_yaml.c_str(), static_cast<long long>(data.size()),
              fit.at("dynamics_loss"));

  // 2. An agent acting through a switch between the real environment and the model.
  auto real = build_env();
  SurrogateEnvironment::Options options;  // borrows reward, termination, time limit and reset
  auto surrogate = std::make_shared<SurrogateEnvironment>(model, real, options);
  SwitchEnvironment env(real, surrogate);
  BuildContext actx = ctx.child("agent");
  actx.env = mctx.env;
  actx.physics = mctx.physics;
  auto agent = Spec<Agent>::from_node(config::parse_yaml("{type: PPO, initial_log_std: 0.5}", "<example>"), "agent").build(actx);
  const auto physics = physics_of(*real);
  const auto& coords = real->spec().coordinates;
  const std::int64_t N = static_cast<std::int64_t>(coords.size());
  const double dt = real->spec().dt;
  const int segment = 20, segments = quick ? 6 : 10;
  StepResult r = env.reset(7);
  bool ok = true;
  std::printf("\n%-8s %-10s %6s %18s %22s\n", "segment", "env", "steps", "model state error", "constant velocity error");
  for (int s = 0; s < segments; ++s) {
    const at::Tensor start = env.state();
    at::Tensor truth = start.clone(), constant = start.clone();
    bool episode_ended = false;
    for (int t = 0; t < segment; ++t) {
      const at::Tensor action = agent->act({r.observation}).action;
      const at::Tensor u = physical_input(real->spec(), action).to(at::kDouble);
      r = env.step(action);
      episode_ended = episode_ended || r.truncated.any().item<bool>() || r.terminated.any().item<bool>();
      truth = physics->step(truth, u);  // where the simulator would be
      constant = at::cat({constant.narrow(1, 0, N) + dt * constant.narrow(1, N, N), constant.narrow(1, N, N)}, 1);
    }
    const bool imagined = env.in_surrogate();
    if (imagined && !episode_ended) {
      auto rms = [&](const at::Tensor& x) { return wrap_angles(x - truth, coords).pow(2).mean().sqrt().item<double>(); };
      const double model_error = rms(env.state()), cv_error = rms(constant);
      std::printf("%-8d %-10s %6d %18.4g %22.4g\n", s, "surrogate", segment, model_error, cv_error);
      ok = ok && std::isfinite(model_error) && model_error < cv_error;
    } else {
      std::printf("%-8d %-10s %6d %18s %22s\n", s, imagined ? "surrogate" : "real", segment, imagined ? "(episode ended)" : "-", "-");
    }
    // 3. Switch, continuing from the current state.
    const at::Tensor before = env.state();
    r = env.switch_environment();
    if (!env.state().equal(before)) {
      std::printf("the switch lost the state\n");
      ok = false;
    }
  }
  std::printf("\n%s\n", ok ? "ok: every switch kept the state; the model beat constant velocity in every surrogate segment"
                            : "FAILED");
  return ok ? 0 : 1;
}
