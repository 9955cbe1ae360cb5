// LBPO over SAC: the shared dreaming update (algorithms/dreaming/) driven by SAC — on its
// schedule inside Dyna(LNNc full, SAC), climbing the critics' values through a world model,
// refusing to run without one, and resuming exactly (the replay buffer's states, dreaming's RNG).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/agent.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "support/helpers.hpp"
#include "support/run_files.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {
std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

const std::vector<std::string> small_sac = {"agent.actor_hidden=[32,32]", "agent.critic_hidden=[32,32]", "agent.batch_size=32",
                                            "agent.learning_starts=10"};
}  // namespace

TEST_CASE("LBPO over SAC dreams through Dyna's Lagrangian model every k gradient steps", "[sac][dreaming][lagrangian]") {
  auto run = load_run(config_path("lbpo_sac/pendulum.yaml"),
                      {"agent.world_update_every=20", "agent.planning_batch_size=8", "agent.num_planning_steps=2",
                       "agent.branch_length.from=2", "agent.branch_length.to=2", "agent.world_model.hidden=[16,16]",
                       "agent.world_model.training.num_sgd_iters=3", "agent.model_free_agent.learning_starts=10",
                       "agent.model_free_agent.actor_hidden=[32,32]", "agent.model_free_agent.critic_hidden=[32,32]",
                       "agent.model_free_agent.batch_size=32", "agent.model_free_agent.dreaming_every=10",
                       "agent.model_free_agent.dreaming.batch_size=16", "agent.model_free_agent.dreaming.num_sgd_iters=2"});
  Session session(run);
  const auto updates = train_updates(session, run, 40);
  for (std::size_t i = 0; i < updates.size(); ++i) {
    INFO("update " << i);
    // One real step an update; gradient steps from the 10th real step on: after update i, i − 8.
    const bool dreamed = i >= 9 && (i - 8) % 10 == 0;
    REQUIRE(updates[i].count("model_free_agent.Dreaming.loss") == (dreamed ? 1u : 0u));
    if (!dreamed) continue;
    CHECK(std::isfinite(updates[i].at("model_free_agent.Dreaming.loss")));
    CHECK(updates[i].at("model_free_agent.Dreaming.skipped_steps") == 0.0);
    CHECK(updates[i].count("model_free_agent.Dreaming.outside_support") == 1);
    CHECK(updates[i].count("model_free_agent.Dreaming.fitted_return_min") == 0);  // SAC fits no returns
  }
}

TEST_CASE("SAC's dreaming climbs its critics' values along the model's states", "[sac][dreaming]") {
  // The true dynamics as the model, no exploration noise and the same start states every
  // iteration: twenty steps of the actor on one fixed objective, which must rise.
  auto overrides = small_sac;
  for (const char* o : {"+agent.dreaming.world_model=GroundTruth", "+agent.dreaming.action_noise=0", "+agent.dreaming.batch_size=all",
                        "+agent.dreaming.num_sgd_iters=20", "+agent.dreaming.lr=1.0e-3", "+agent.dreaming.horizon=3",
                        "agent.dreaming_every=30"})
    overrides.push_back(o);
  auto run = load_run(config_path("sac/pendulum.yaml"), overrides);
  Session session(run);
  const auto updates = train_updates(session, run, 39);
  const Metrics& m = updates[38];  // gradient step 30
  REQUIRE(m.count("Dreaming.value_first") == 1);
  INFO("values " << m.at("Dreaming.value_first") << " -> " << m.at("Dreaming.value_last"));
  CHECK(m.at("Dreaming.value_last") > m.at("Dreaming.value_first"));
  CHECK(m.at("Dreaming.diverged_trajectories") == 0.0);
}

TEST_CASE("SAC's dreaming without a world model is refused with the way to give one", "[sac][dreaming]") {
  auto overrides = small_sac;
  overrides.push_back("+agent.dreaming.horizon=2");
  overrides.push_back("agent.dreaming_every=1");
  auto run = load_run(config_path("sac/pendulum.yaml"), overrides);
  Session session(run);
  CHECK_THROWS_WITH(train_updates(session, run, 12), Catch::Contains("needs a world model") && Catch::Contains("world_model:"));
}

TEST_CASE("an LBPO-over-SAC run resumed for longer continues exactly: the replay states and dreaming's RNG", "[sac][dreaming][resume]") {
  const std::string args =
      "agent.actor_hidden=[32,32] agent.critic_hidden=[32,32] agent.batch_size=32 agent.learning_starts=150"
      " +agent.dreaming.world_model=GroundTruth +agent.dreaming.batch_size=16 +agent.dreaming.num_sgd_iters=2 agent.dreaming_every=100"
      " runner.report_every=200 runner.eval_episodes=2";
  const ResumeComparison c = compare_resumed(scratch_dir("sac-dreaming-resume"), config_path("sac/pendulum.yaml"), args, 800, 400);
  INFO(c.output);
  REQUIRE(c.whole.size() == 4);
  CHECK(read(c.whole_dir / "metrics.csv").find("Dreaming.loss") != std::string::npos);  // it dreamed before and after the cut
  CHECK(c.resumed == c.whole);
}
