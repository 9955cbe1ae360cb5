// Dyna, nested Dyna, the dreaming updater and the LBPO composition (CI-sized, fixed seeds).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/agent.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/registry.hpp"
#include "athletes/world_model.hpp"
#include "worlds/ground_truth/ground_truth.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "support/helpers.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

void check_finite(const Metrics& m) {
  for (const auto& [k, v] : m) {
    INFO(k);
    CHECK(std::isfinite(v));
  }
}

// A PPO run on Pendulum (16 envs, 32-step rollouts) with the given updaters, in scratch dir `name`.
LoadedRun pendulum_ppo_run(const std::string& name, const std::string& updaters) {
  const auto dir = scratch_dir(name);
  write_text(dir / "dream.yaml", "seed: 0\nenv: {type: Pendulum-v1, num_envs: 16}\nagent:\n  type: PPO\n  lr_actor: 1.0e-3\n"
                                 "  updaters:\n" + updaters +
                                 "runner: {type: OnPolicy, rollout_steps: 32, total_steps: 1024, report_every: 512}\n");
  return load_run((dir / "dream.yaml").string(), {});
}

}  // namespace

TEST_CASE("LBPO on Pendulum: a short run completes with finite metrics and no non-finite world-model rows", "[dyna][lbpo]") {
  auto run = load_run(config_path("lbpo/pendulum.yaml"),
                      {"seed=3", "agent.num_planning_steps=64", "agent.world_model.training.num_sgd_iters=50",
                       "runner.total_steps=4096", "runner.report_every=2048", "runner.eval_episodes=2"});
  Session session(run);
  auto metrics = train_updates(session, run, 2);
  for (const auto& m : metrics) {
    check_finite(m);
    CHECK(m.at("world_model.non_finite_rows") == 0);
    CHECK(m.count("model_free_agent.actor_loss"));     // the real update
    CHECK(m.count("model_free_agent.Dreaming.loss"));  // its dreaming, from real states
    CHECK(m.count("model_free_agent.planning.actor_loss"));          // the planning update
    CHECK_FALSE(m.count("model_free_agent.planning.Dreaming.loss"));  // the recipe dreams from real states only
  }
  // Dreaming from imagined states as well, when asked.
  auto imagined = load_run(config_path("lbpo/pendulum.yaml"),
                           {"seed=3", "agent.num_planning_steps=64", "agent.world_model.training.num_sgd_iters=50",
                            "runner.total_steps=4096", "runner.report_every=2048", "runner.eval_episodes=2",
                            "agent.model_free_agent.updaters.1.from_imagined=true"});
  Session both(imagined);
  for (const auto& m : train_updates(both, imagined, 2)) {
    check_finite(m);
    CHECK(m.count("model_free_agent.planning.Dreaming.loss"));
  }
}

TEST_CASE("a Dreaming updater of 0 iterations dreams nothing and reports nothing non-finite", "[dyna][dreaming]") {
  // LBPO without dreaming by one number (the recipe kept otherwise): before, its metrics' means
  // over no iterations were NaN and the runner stopped the run at its first update.
  auto run = load_run(config_path("lbpo/pendulum.yaml"),
                      {"seed=2", "agent.num_planning_steps=64", "agent.world_model.training.num_sgd_iters=20", "runner.total_steps=2048",
                       "runner.report_every=1024", "runner.eval_episodes=1", "agent.model_free_agent.updaters.1.num_sgd_iters=0"});
  Session session(run);
  for (const auto& m : train_updates(session, run, 2)) {
    check_finite(m);
    CHECK(m.at("model_free_agent.Dreaming.skipped_updates") == 1.0);
    CHECK(m.count("model_free_agent.Dreaming.value_first") == 0);
  }
}

TEST_CASE("a Dyna run's world model beats constant velocity on fresh real transitions", "[dyna]") {
  auto run = load_run(config_path("lbpo/pendulum.yaml"),
                      {"seed=1", "agent.num_planning_steps=0", "agent.world_model.training.num_sgd_iters=400",
                       "agent.model_free_agent.updaters=[Proximal]"});
  Session session(run);
  auto metrics = train_updates(session, run, 3);
  const auto& last = metrics.back();
  INFO("model " << last.at("world_model.fresh_rmse") << " constant velocity " << last.at("world_model.fresh_rmse_constant_velocity"));
  CHECK(last.at("world_model.fresh_rmse") < 0.5 * last.at("world_model.fresh_rmse_constant_velocity"));
}

TEST_CASE("Dyna{Dyna{PPO}} builds, trains and names its metrics by nesting path", "[dyna][nested]") {
  const auto dir = scratch_dir("nested_dyna");
  write_text(dir / "nested.yaml", R"(
seed: 0
env: {type: Pendulum-v1, num_envs: 4}
agent:
  type: Dyna
  num_planning_steps: 16
  planning_batch_size: 4
  world_model: {type: MLP, training: {num_sgd_iters: 5}}
  model_free_agent:
    type: Dyna
    num_planning_steps: 8
    planning_batch_size: 4
    world_model: {type: GroundTruth}
    model_free_agent: {type: PPO}
runner: {type: OnPolicy, rollout_steps: 16, total_steps: 256, report_every: 64, eval_episodes: 1}
)");
  auto run = load_run((dir / "nested.yaml").string(), {});
  Session session(run);
  auto metrics = train_updates(session, run, 2);
  for (const auto& m : metrics) check_finite(m);
  CHECK(metrics.back().count("model_free_agent.model_free_agent.actor_loss"));
  CHECK(metrics.back().count("model_free_agent.buffer_size"));
  // And through the runner with a run directory, checkpoint and all.
  auto result = run_command(cli() + " train " + (dir / "nested.yaml").string() + " --run-dir " + (dir / "run").string());
  INFO(result.output);
  CHECK(result.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "run" / "summary.json"));
}

TEST_CASE("dreaming on GroundTruth raises the imagined critic value it optimises", "[dyna][dreaming]") {
  auto run = pendulum_ppo_run("dreaming", "    - {type: Proximal, num_sgd_iters: 5}\n"
                                           "    - {type: Dreaming, world_model: GroundTruth, horizon: 5, num_sgd_iters: 40}\n");
  Session session(run);
  auto metrics = train_updates(session, run, 2);
  for (const auto& m : metrics) {
    check_finite(m);
    INFO("first " << m.at("Dreaming.value_first") << " last " << m.at("Dreaming.value_last"));
    CHECK(m.at("Dreaming.value_last") > m.at("Dreaming.value_first"));
  }
}

TEST_CASE("Dyna's planning gate skips planning while the model is worse than constant velocity", "[dyna][gate]") {
  // An MLP fitted with one SGD step of a tiny learning rate predicts far worse than "velocity
  // unchanged"; the gate then skips planning, and `always` plans regardless.
  for (const char* gate : {"model_beats_constant_velocity", "always"}) {
    auto run = load_run(config_path("dyna/mlp_pendulum.yaml"),
                        {"agent.world_model.training.num_sgd_iters=1", "agent.world_model.training.lr=1.0e-9",
                         "runner.rollout_steps=16", "agent.num_planning_steps=8",
                         std::string("agent.planning_gate=") + gate});
    Session session(run);
    const auto updates = train_updates(session, run, 3);
    const bool gated = std::string(gate) != "always";
    for (std::size_t i = 1; i < updates.size(); ++i) {
      INFO(gate << ", update " << i);
      CHECK(updates[i].at("world_model.fresh_rmse") > updates[i].at("world_model.fresh_rmse_constant_velocity"));
      CHECK(updates[i].at("planning.skipped") == (gated ? 1.0 : 0.0));
      CHECK(updates[i].count("model_free_agent.planning.actor_loss") == (gated ? 0u : 1u));
    }
  }
}

TEST_CASE("dreaming drops imagined trajectories that diverge: no NaN reaches the loss or the actor", "[dyna][dreaming][nan]") {
  // The pendulum's true dynamics diverging (NaN) wherever θ̇ > 1: a world model failing on part of
  // the state space, as an untrained LNNc with a singular mass matrix does
  // (ShiftedGroundTruthForTests, registered in model_exploitation_test.cpp).
  auto run = pendulum_ppo_run("dreaming_nan", "    - {type: Dreaming, world_model: {type: ShiftedGroundTruthForTests, diverge_above: 1.0}, "
                                              "horizon: 5, num_sgd_iters: 3}\n");
  Session session(run);
  auto metrics = train_updates(session, run, 1);
  check_finite(metrics.back());
  INFO("diverged " << metrics.back().at("Dreaming.diverged_trajectories"));
  CHECK(metrics.back().at("Dreaming.diverged_trajectories") > 0);  // some start states had θ̇ > 1
  CHECK(metrics.back().at("Dreaming.skipped_steps") == 0);          // and none of them reached a gradient
  TensorMap saved;
  session.agent().save(saved, "agent.");
  for (const auto& [key, tensor] : saved)
    if (at::isFloatingType(tensor.scalar_type())) {
      INFO(key);
      CHECK(tensor.isfinite().all().item<bool>());
    }
}

TEST_CASE("the Table C.1 recipes build as the thesis composes LBPO, and take an update", "[dyna][lbpo][thesis]") {
  for (const char* env : {"pendulum", "cartpole", "acrobot"}) {
    INFO(env);
    // CI-sized: the recipe's own values except for the update and planning sizes.
    auto run = load_run(config_path(std::string("lbpo/thesis/") + env + ".yaml"),
                        {"env.num_envs=4", "runner.rollout_steps=8", "agent.num_planning_steps=4",
                         "agent.world_model.training.num_sgd_iters=3", "agent.world_model.num_lagrangians=8",
                         "agent.world_model.hidden=[16,16]", "agent.planning_batch_size=4"});
    const std::string resolved = config::emit_yaml(run.resolved);
    CHECK_THAT(resolved, Catch::Contains("mode: full") && Catch::Contains("action_input: lagrangian") &&
                             Catch::Contains("returns: monte_carlo") && Catch::Contains("lr_actor: 5e-05"));
    Session session(run);
    auto metrics = train_updates(session, run, 1);
    check_finite(metrics.back());
    CHECK(metrics.back().count("model_free_agent.planning.Dreaming.loss"));
  }
}
