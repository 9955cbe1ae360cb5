// The agent/rollout seam: the collector's Rollout saved and loaded mid-collection, the rollout
// length set once (by the collector), updaters typed for the agents they update, and what the
// collector reports and encodes each step.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "algorithms/ppo/actor_critic_updater.hpp"
#include "athletes/agent.hpp"
#include "athletes/collector.hpp"
#include "athletes/config/error.hpp"
#include "athletes/environment.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"
#include "athletes/run_config.hpp"
#include "athletes/space.hpp"
#include "athletes/spec.hpp"
#include "athletes/src/runners/loop_steps.hpp"
#include "athletes/training.hpp"
#include "support/helpers.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;
using Catch::Matchers::Contains;

namespace {

std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

// Agent, environment and collector state as the runner checkpoints them.
TensorMap snapshot(Session& s, const Collector& c) {
  TensorMap m;
  s.agent().save(m, "agent.");
  s.env().save(m, "env.");
  c.save(m, "collector.");
  return m;
}

}  // namespace

TEST_CASE("a Rollout round-trips through save and load in the middle of a collection", "[rollout]") {
  for (const std::string name : {"ppo/cartpole", "ppo/pendulum", "lbpo/pendulum"}) {
    DYNAMIC_SECTION(name) {
      std::vector<std::string> overrides{"runner.rollout_steps=12"};
      if (name.rfind("lbpo", 0) == 0) overrides.push_back("agent.num_planning_steps=8");
      auto run = load_run(config_path(name + ".yaml"), overrides);
      // Collect 7 of 12 steps, save everything through a file, then finish the rollout and update
      // twice: once in the session that collected, once in a fresh one loaded from the file.
      Session first(run);
      Collector a(first.env(), 12, first.context().device);
      a.start(first.env().reset(5), first.agent());
      for (int t = 0; t < 7; ++t) a.step(first.agent());
      const auto file = scratch_dir("rollout-roundtrip") / "mid.ckpt";
      save_tensor_map(snapshot(first, a), file);

      Session second(run);
      Collector b(second.env(), 12, second.context().device);
      const TensorMap loaded = load_tensor_map(file);
      second.agent().load(loaded, "agent.");
      second.env().load(loaded, "env.");
      b.load(loaded, "collector.");
      CHECK(b.rollout().size() == 7);
      CHECK(b.rollout().has_pending());
      // Everything the rollout holds came back: the rows, the step in flight, the previous actions.
      TensorMap saved_a, saved_b;
      a.rollout().save(saved_a, "");
      b.rollout().save(saved_b, "");
      REQUIRE(saved_a.size() == saved_b.size());
      for (const auto& [key, tensor] : saved_a) {
        INFO(key);
        CHECK(torch::equal(tensor, saved_b.at(key)));
      }
      UpdateContext context;
      for (int round = 0; round < 2; ++round) {
        while (!a.rollout().full()) a.step(first.agent());
        while (!b.rollout().full()) b.step(second.agent());
        const Metrics ma = first.agent().update(a.rollout(), context), mb = second.agent().update(b.rollout(), context);
        a.rollout().clear();
        b.rollout().clear();
        REQUIRE(!ma.empty());
        for (const auto& [key, value] : ma) {
          if (key.find("time.") != std::string::npos) continue;
          INFO("round " << round << " " << key);
          CHECK(mb.at(key) == value);
        }
      }
      TensorMap end_a = snapshot(first, a), end_b = snapshot(second, b);
      for (const auto& [key, tensor] : end_a) {
        INFO(key);
        CHECK(torch::equal(tensor, end_b.at(key)));
      }
    }
  }
}

TEST_CASE("the rollout length is set once: an agent's own setting is a config error at its line", "[rollout][config]") {
  const auto dir = scratch_dir("rollout-length");
  write_text(dir / "ppo.yaml",
             "seed: 0\nenv: {type: CartPole-v1, num_envs: 2}\nagent:\n  type: PPO\n  rollout_steps: 64\nrunner: {type: OnPolicy}\n");
  try {
    load_run((dir / "ppo.yaml").string(), {});
    FAIL("a PPO rollout_steps was accepted");
  } catch (const config::ConfigError& e) {
    CHECK(e.path() == "agent.rollout_steps");
    CHECK(e.mark().line == 5);
    CHECK_THAT(e.what(), Contains("ppo.yaml:5") && Contains("runner.rollout_steps"));
  }
  // Dyna's and its model-free agent's, in a recipe, and as command-line overrides.
  for (const std::string key : {"agent.rollout_steps=64", "agent.model_free_agent.rollout_steps=64"}) {
    INFO(key);
    CHECK_THROWS_WITH(load_run(config_path("lbpo/pendulum.yaml"), {"+" + key}), Contains("runner.rollout_steps"));
  }
  // Through the command: exit code 2, nothing run.
  auto r = run_command(cli() + " train " + config_path("lbpo/pendulum.yaml") + " +agent.rollout_steps=64 --run-dir " +
                       (dir / "run").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("agent.rollout_steps") && Contains("runner.rollout_steps"));
  CHECK_FALSE(std::filesystem::exists(dir / "run"));
  // The one setting reaches Dyna's real rollout and PPO's update: 16 steps × 8 environments.
  auto run = load_run(config_path("lbpo/pendulum.yaml"), {"runner.rollout_steps=16", "agent.num_planning_steps=4",
                                                          "agent.world_model.training.num_sgd_iters=2"});
  Session session(run);
  const auto metrics = train_updates(session, run, 1);
  CHECK(metrics.front().at("buffer_size") == 16 * 8);
}

// ---- an agent family of its own, with its own updater kind ------------------------------------------

namespace athletes {

class TallyUpdater {
 public:
  virtual ~TallyUpdater() = default;
  virtual double add() = 0;
};

ATHLETES_DECLARE_KIND(TallyUpdater);
ATHLETES_DEFINE_KIND(TallyUpdater);

}  // namespace athletes

namespace athletes::testing {
namespace {

class PlusOne final : public TallyUpdater {
 public:
  struct Config {};
  PlusOne(const Config&, BuildContext&) {}
  double add() override { return 1; }
};

// An agent whose updates are a list of TallyUpdaters: nothing registered for PPO fits it.
class Tally final : public Agent {
 public:
  struct Config {
    std::vector<Spec<TallyUpdater>> updaters;
  };
  Tally(const Config& c, BuildContext& ctx) {
    for (const auto& u : c.updaters) updaters_.push_back(u.build(ctx));
  }
  Decision act(const ActInput& in) override { return {at::zeros({in.observation.size(0)}, at::kLong)}; }
  at::Tensor act_deterministic(const at::Tensor& obs) override { return at::zeros({obs.size(0)}, at::kLong); }
  Metrics update(const Rollout&, UpdateContext&) override {
    double sum = 0;
    for (auto& u : updaters_) sum += u->add();
    return {{"tally", sum}};
  }
  void save(TensorMap&, const std::string&) const override {}
  void load(const TensorMap&, const std::string&) override {}

 private:
  std::vector<std::unique_ptr<TallyUpdater>> updaters_;
};

ATHLETES_REGISTER(TallyUpdater, PlusOne, "PlusOne");
ATHLETES_REGISTER(Agent, Tally, "Tally");

}  // namespace
}  // namespace athletes::testing

TEST_CASE("an updater given to an agent it cannot update is refused when the config is read", "[rollout][updaters]") {
  const auto dir = scratch_dir("typed-updaters");
  write_text(dir / "tally.yaml", "seed: 0\nenv: {type: CartPole-v1}\nagent:\n  type: Tally\n  updaters:\n    - PlusOne\n    - type: Dreaming\n");
  try {
    load_run((dir / "tally.yaml").string(), {});
    FAIL("Dreaming was accepted as a TallyUpdater");
  } catch (const config::ConfigError& e) {
    CHECK(e.path() == "agent.updaters.1.type");
    CHECK(e.mark().line == 7);
    CHECK_THAT(e.what(), Contains("unknown TallyUpdater 'Dreaming'") && Contains("PlusOne"));
  }
  // And the other way round: PPO's updaters are ActorCriticUpdaters.
  CHECK_THROWS_WITH(load_run(config_path("ppo/cartpole.yaml"), {"agent.updaters=[PlusOne]"}),
                    Contains("unknown ActorCriticUpdater 'PlusOne'") && Contains("Proximal") && Contains("Dreaming"));
  // A matching pairing builds and runs.
  write_text(dir / "ok.yaml", "seed: 0\nenv: {type: CartPole-v1}\nagent: {type: Tally, updaters: [PlusOne, PlusOne]}\n"
                              "runner: {type: OnPolicy, rollout_steps: 4}\n");
  auto run = load_run((dir / "ok.yaml").string(), {});
  Session session(run);
  CHECK(train_updates(session, run, 1).front().at("tally") == 2);
  // `athletes list` knows the kinds PPO's family registered.
  auto listed = run_command(cli() + " list ActorCriticUpdater");
  CHECK(listed.exit_code == 0);
  CHECK_THAT(listed.output, Contains("Proximal") && Contains("Dreaming") && Contains("metrics_prefix"));
}

TEST_CASE("the report counts the episodes that ended by either flag and the encoded actions keep their values", "[rollout][report]") {
  // The flags are read in place where they are host booleans and through the tensor ops
  // otherwise: both give the same episodes.
  StepResult r;
  r.episode_return = torch::tensor({-1.0, -2.0, -4.0, -8.0}, torch::kDouble);
  r.episode_length = torch::tensor({10, 20, 30, 40}, torch::kLong);
  const auto as_flags = [](std::vector<std::int64_t> v) { return torch::tensor(v, torch::kLong).to(torch::kBool); };
  const auto count = [&](const at::Tensor& terminated, const at::Tensor& truncated) {
    r.terminated = terminated;
    r.truncated = truncated;
    Reporting report(1000);
    report.add_episodes(r);
    const Evaluation none(1000, 0);
    const Metrics row = report.row(4, 1.0, 4, none);
    return std::make_tuple(report.episodes(), row.at("return_mean"), row.at("episode_length"));
  };
  const auto in_place = count(as_flags({1, 0, 0, 0}), as_flags({0, 0, 1, 0}));
  CHECK(in_place == std::make_tuple(std::int64_t{2}, -2.5, 20.0));
  CHECK(count(as_flags({1, 0, 0, 0}).to(torch::kUInt8), as_flags({0, 0, 1, 0}).to(torch::kUInt8)) == in_place);
  const at::Tensor strided = as_flags({1, 9, 0, 9, 0, 9, 0, 9}).view({4, 2}).select(1, 0);  // 1 0 0 0, not contiguous
  CHECK(count(strided, as_flags({0, 0, 1, 0})) == in_place);
  CHECK(std::get<0>(count(as_flags({0, 0, 0, 0}), as_flags({0, 0, 0, 0}))) == 0);

  const Space box = Space::box({-2.0}, {2.0});
  const at::Tensor flat = torch::tensor({0.5f, -1.5f, 3.0f}).view({3, 1});
  CHECK(torch::equal(encode_action(box, flat), flat));
  const at::Tensor other = encode_action(box, torch::tensor({0.5, -1.5, 3.0}, torch::kDouble));
  CHECK(other.scalar_type() == torch::kFloat);
  CHECK(torch::equal(other, flat));
  const at::Tensor one_hot = encode_action(Space::discrete(3), torch::tensor({2, 0}, torch::kLong));
  CHECK(torch::equal(one_hot, torch::tensor({0.0f, 0.0f, 1.0f, 1.0f, 0.0f, 0.0f}).view({2, 3})));
}
