// SAC and the OffPolicy runner: the replay buffer's ring and checkpoint, the refusal of discrete
// actions, learning Pendulum, and resuming exactly (replay data, optimizers, temperature, RNG).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "algorithms/sac/replay_buffer.hpp"
#include "athletes/agent.hpp"
#include "athletes/environment.hpp"
#include "athletes/physics.hpp"
#include "athletes/world_model.hpp"
#include "athletes/rollout.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "support/environments.hpp"
#include "support/helpers.hpp"
#include "support/run_files.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {
std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

// A rollout of `steps` rows of 2 sub-environments whose observation entry 0 is the row's number.
Rollout numbered_rollout(const Environment& env, std::int64_t steps, std::int64_t first) {
  Rollout r(env.spec(), steps, at::kCPU);
  for (std::int64_t t = 0; t < steps; ++t) {
    Decision d;
    d.action = at::zeros({2, 1}, at::kFloat);
    r.begin(at::full({2, 3}, static_cast<float>(first + t), at::kFloat), at::zeros({2, 2}, at::kDouble), d);
    StepResult reply;
    reply.observation = at::full({2, 3}, static_cast<float>(first + t + 1), at::kFloat);
    reply.final_observation = reply.observation;
    reply.state = at::zeros({2, 2}, at::kDouble);
    reply.final_state = reply.state;
    reply.reward = at::full({2}, static_cast<double>(first + t), at::kDouble);
    reply.terminated = at::tensor({static_cast<int>(t % 2 == 1), 0}).to(at::kBool);
    reply.truncated = at::zeros({2}, at::kBool);
    reply.episode_return = at::zeros({2}, at::kDouble);
    reply.episode_length = at::zeros({2}, at::kLong);
    r.complete(reply);
  }
  return r;
}
}  // namespace

TEST_CASE("the replay buffer keeps the newest rows in its ring and reads back from a checkpoint", "[sac][replay]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 2}");
  ReplayBuffer buffer(5, 3, 1);
  buffer.append(numbered_rollout(*env, 2, 0));  // rows 0, 0, 1, 1
  CHECK(buffer.size() == 4);
  buffer.append(numbered_rollout(*env, 2, 10));  // rows 10, 10, 11, 11: two overwrite the oldest
  CHECK(buffer.size() == 5);
  auto generator = at::make_generator<at::CPUGeneratorImpl>(3);
  const ReplayBatch b = buffer.sample(400, generator);
  const at::Tensor seen = std::get<0>(at::_unique(b.observations.select(1, 0)));
  // Of rows 0 0 1 1 10 10 11 11 in a ring of 5, the last five: 1 10 10 11 11.
  CHECK(at::equal(seen, at::tensor({1.0f, 10.0f, 11.0f})));
  CHECK(at::equal(b.next_observations.select(1, 0), b.observations.select(1, 0) + 1));
  CHECK(at::equal(b.rewards, b.observations.select(1, 0)));
  // Row t of env 0 terminated where t is odd; env 1 never.
  CHECK(b.terminated.max().item<float>() == 1.0f);
  TensorMap saved;
  buffer.save(saved, "b.");
  ReplayBuffer again(5, 3, 1);
  again.load(saved, "b.");
  auto g1 = at::make_generator<at::CPUGeneratorImpl>(9), g2 = at::make_generator<at::CPUGeneratorImpl>(9);
  CHECK(at::equal(buffer.sample(50, g1).observations, again.sample(50, g2).observations));
  // More rows than the ring holds: the newest.
  ReplayBuffer small(3, 3, 1);
  small.append(numbered_rollout(*env, 4, 0));  // 8 rows: 0 0 1 1 2 2 3 3
  const ReplayBatch s = small.sample(200, generator);
  CHECK(at::equal(std::get<0>(at::_unique(s.observations.select(1, 0))), at::tensor({2.0f, 3.0f})));
  ReplayBuffer other(2, 3, 1);
  CHECK_THROWS_WITH(other.load(saved, "b."), Catch::Contains("does not fit"));
}

TEST_CASE("SAC refuses a discrete action space with the reason", "[sac]") {
  const LoadedRun run = load_run(config_path("sac/pendulum.yaml"), {"env=cartpole", "env.num_envs=1"});
  CHECK_THROWS_WITH(Session(run), Catch::Contains("continuous (Box) action space") && Catch::Contains("CartPole-v1"));
}

TEST_CASE("SAC learns Pendulum within 5,000 real steps (CI-sized networks)", "[sac][learning]") {
  // rl-zoo's Pendulum settings with 2 × 64 networks and batches of 64: −200 is reached around
  // 4,000 steps on seed 0 (the 2 × 256 recipe: 5,000).
  auto run = load_run(config_path("sac/pendulum.yaml"), {"runner.total_steps=5000", "agent.actor_hidden=[64,64]",
                                                        "agent.critic_hidden=[64,64]", "agent.batch_size=64"});
  Session session(run);
  auto outcome = session.run(nullptr, nullptr, false);
  INFO("final evaluation " << outcome.summary["eval_return_mean"]);
  CHECK(outcome.summary["eval_return_mean"] >= -300);
}

TEST_CASE("an off-policy run resumed for longer continues exactly: replay data, optimizers, temperature, RNG", "[sac][runner][resume]") {
  const std::string args = "agent.actor_hidden=[32,32] agent.critic_hidden=[32,32] agent.batch_size=32 agent.learning_starts=150"
                           " runner.report_every=200 runner.eval_episodes=2";
  const ResumeComparison c = compare_resumed(scratch_dir("sac-resume"), config_path("sac/pendulum.yaml"), args, 800, 400);
  INFO(c.output);
  CHECK(c.whole.size() == 4);  // four reports
  CHECK(c.resumed == c.whole);
}

TEST_CASE("MBPO-style Dyna over SAC fits its model every k real steps and fills SAC's model buffer", "[sac][dyna][mbpo]") {
  const std::vector<std::string> small = {
      "agent.world_update_every=20", "agent.planning_batch_size=10", "agent.num_planning_steps=3", "agent.branch_length.from=3",
      "agent.branch_length.to=3", "agent.world_model.members=2", "agent.world_model.member.hidden=[32,32]",
      "agent.world_model.member.training.num_sgd_iters=5", "agent.model_free_agent.learning_starts=10",
      "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]",
      "agent.model_free_agent.batch_size=32"};
  auto run = load_run(config_path("mbpo/pendulum.yaml"), small);
  Session session(run);
  const auto updates = train_updates(session, run, 45);
  for (std::size_t i = 0; i < updates.size(); ++i) {
    INFO("update " << i);
    const bool fitted = (i + 1) % 20 == 0;  // every 20 real steps (one environment, train_freq 1)
    CHECK(updates[i].count("world_model.dynamics_loss") == (fitted ? 1u : 0u));
    CHECK(updates[i].count("model_free_agent.planning.model_buffer_size") == (fitted ? 1u : 0u));
    if (i >= 10) CHECK(updates[i].at("model_free_agent.gradient_steps") == 1.0);  // after the warm-up, one per real step
  }
  CHECK(updates[19].at("model_free_agent.planning.model_buffer_size") == 30.0);  // 10 branches of 3 imagined steps
  CHECK(updates[39].at("model_free_agent.planning.model_buffer_size") == 60.0);
  // The model buffer is in the checkpoint: a session loaded from it continues alike.
  TensorMap saved;
  session.agent().save(saved, "agent.");
  CHECK(saved.at("agent.model_free_agent.model_buffer.observations").size(0) == 60);
  CHECK(saved.at("agent.steps_since_fit").item<std::int64_t>() == 5);
  // Without a share of imagined data SAC refuses the planning rollouts rather than mixing them in.
  auto plain = small;
  plain.push_back("agent.model_free_agent.real_ratio=1.0");
  auto refused = load_run(config_path("mbpo/pendulum.yaml"), plain);
  Session s2(refused);
  CHECK_THROWS_WITH(train_updates(s2, refused, 20), Catch::Contains("real_ratio"));
}

TEST_CASE("SAC's gradient steps on the host kernels equal those through libtorch's modules", "[sac][host]") {
  // The same seed, twenty real steps and ten gradient steps each way: the same parameters (the
  // actor, both critics, their targets, log α and the optimizers' moments) and losses to float32
  // rounding (the paths sum in different orders).
  const std::vector<std::string> small = {"agent.actor_hidden=[64,64]", "agent.critic_hidden=[64,64]", "agent.batch_size=64",
                                          "agent.learning_starts=10"};
  std::vector<Metrics> m[2];
  TensorMap saved[2];
  for (int host = 0; host < 2; ++host) {
    auto overrides = small;
    overrides.push_back(std::string("agent.host_kernels=") + (host ? "true" : "false"));
    auto run = load_run(config_path("sac/pendulum.yaml"), overrides);
    Session session(run);
    m[host] = train_updates(session, run, 20);
    session.agent().save(saved[host], "agent.");
  }
  for (const char* k : {"critic_loss", "actor_loss", "alpha"}) {
    INFO(k);
    CHECK(m[1].back().at(k) == Approx(m[0].back().at(k)).epsilon(1e-3));
  }
  for (const auto& [key, t] : saved[0]) {
    if (key.find("actor.") == std::string::npos && key.find("q1") == std::string::npos && key.find("q2") == std::string::npos &&
        key.find("log_alpha") == std::string::npos)
      continue;
    if (!t.is_floating_point()) continue;
    INFO(key);
    const double scale = std::max(t.abs().max().item<double>(), 1e-6);
    CHECK((saved[1].at(key) - t).abs().max().item<double>() <= 1e-3 * scale);
  }
}

TEST_CASE("LBPO's full-mode LNNc plans under SAC: SAC hands the model its policy", "[sac][dyna][lagrangian]") {
  // Dyna(LNNc full, SAC): the model is fitted with SAC's squashed mean inside its Lagrangian and
  // plans with it; without an actor the full-mode model would refuse to predict.
  auto run = load_run(config_path("dyna/lnnc_full_sac_pendulum.yaml"),
                      {"agent.world_update_every=20", "agent.planning_batch_size=8", "agent.num_planning_steps=2",
                       "agent.branch_length.from=2", "agent.branch_length.to=2", "agent.world_model.hidden=[16,16]",
                       "agent.world_model.training.num_sgd_iters=3", "agent.model_free_agent.learning_starts=10",
                       "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]",
                       "agent.model_free_agent.batch_size=32"});
  Session session(run);
  REQUIRE(session.agent().actor() != nullptr);
  const auto updates = train_updates(session, run, 40);
  for (const std::size_t i : {19u, 39u}) {
    INFO("update " << i);
    CHECK(std::isfinite(updates[i].at("world_model.dynamics_loss")));
    CHECK(updates[i].at("planning.ends.time_limit") == 8.0);  // 8 branches of 2 steps
    CHECK(updates[i].at("model_free_agent.planning.model_buffer_size") == (i == 19 ? 16.0 : 32.0));
  }
  // The actor the model sees is SAC's deterministic policy: its input at a state is eval's action.
  auto env = make_env("{type: Pendulum-v1, num_envs: 4}");
  const at::Tensor x = at::rand({4, 2}, at::kDouble) * 2 - 1;
  const at::Tensor observation = physics_of(*env)->observe(x).to(at::kFloat);
  const at::Tensor via_actor = session.agent().actor()->physical_input(x).to(at::kFloat);
  CHECK(at::allclose(via_actor, session.agent().act_deterministic(observation), 1e-5, 1e-6));
}
