// compare_imagined_episodes and `athletes world eval`: a world model's imagined episodes against
// the simulator's from the same start states. The environment's own equations as the model give
// no error and the same returns and ends; a known error in the model shows where it should.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <fstream>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/spec.hpp"
#include "athletes/tools/imagined_episodes.hpp"
#include "support/environments.hpp"
#include "support/helpers.hpp"
#include "support/world_models.hpp"
#include "worlds/ground_truth/ground_truth.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

// The true step with the first velocity `push` faster, or an episode that never ends.
class MisfitTruth final : public AlteredTruth {
 public:
  MisfitTruth(std::shared_ptr<const Physics> physics, double push, bool never_ends)
      : AlteredTruth(physics), push_(push), never_ends_(never_ends) {}
  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override {
    at::Tensor next = truth_.dynamics(x, u, actor).clone();
    next.select(1, n_) += push_;
    return next;
  }
  at::Tensor continues(const at::Tensor& x_next) const override {
    return never_ends_ ? at::ones({x_next.size(0)}, x_next.options()) : truth_.continues(x_next);
  }

 private:
  double push_;
  bool never_ends_;
};

// The true equations, declaring their own physics broken wherever the first velocity is not positive.
class BrokenWhereBackwards final : public AlteredTruth {
 public:
  using AlteredTruth::AlteredTruth;
  at::Tensor physical_margin(const at::Tensor& x, const at::Tensor&, const Actor*) const override { return x.select(1, n_).to(at::kDouble); }
};

// The true equations with the action's effect scaled by `gain` (the action itself scaled).
class ScaledAction final : public AlteredTruth {
 public:
  ScaledAction(std::shared_ptr<const Physics> physics, double gain) : AlteredTruth(physics), gain_(gain) {}
  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override { return truth_.dynamics(x, gain_ * u, actor); }

 private:
  double gain_;
};

std::unique_ptr<Agent> ppo_for(const Environment& env) {
  torch::manual_seed(11);  // its initial weights: the same policy in every run of the tests
  BuildContext ctx;
  ctx.logger = logger();
  ctx.env = std::make_shared<EnvironmentSpec>(env.spec());
  ctx.physics = physics_of(env);
  return Spec<Agent>::from_node(config::parse_yaml("{type: PPO}", "<test>"), "agent").build(ctx);
}

// Pendulum states away from the ±8 the simulator clips θ̇ to.
at::Tensor pendulum_starts(std::int64_t K) {
  at::Generator g = at::make_generator<at::CPUGeneratorImpl>(3);
  const at::Tensor theta = (at::rand({K, 1}, g, at::kDouble) * 2 - 1) * M_PI;
  const at::Tensor theta_dot = (at::rand({K, 1}, g, at::kDouble) * 2 - 1) * 2.0;
  return at::cat({theta, theta_dot}, 1);
}

}  // namespace

TEST_CASE("the environment's own equations imagine the simulator's episodes exactly", "[tools][imagined]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  const GroundTruth truth(physics);
  const StateRange everywhere{at::full({2}, -1e6, at::kDouble), at::full({2}, 1e6, at::kDouble)};
  const auto steps = compare_imagined_episodes(truth, *physics, env->spec(), *agent, pendulum_starts(16), 30, everywhere);
  REQUIRE(steps.size() == 30);
  for (const ImaginedEpisodeStep& s : steps) {
    CHECK(s.open_loop_error <= 1e-12);
    CHECK(s.closed_loop_error <= 1e-12);
    CHECK(s.closed_loop_median <= 1e-12);
    CHECK(s.closed_loop_lost == 0.0);
    CHECK(s.return_error <= 1e-9);
    CHECK(s.model_return == Approx(s.real_return).epsilon(1e-12));
    CHECK(s.reward_error <= 1e-12);
    CHECK(s.continue_error == 0.0);
    CHECK(s.real_alive == 1.0);  // the pendulum never terminates
    CHECK(s.model_alive == 1.0);
    CHECK(s.diverged == 0.0);
    CHECK(s.left_range == 0.0);
  }
  CHECK(steps[0].real_return < 0.0);  // Pendulum's rewards are all negative: the sums are real ones
  CHECK(steps.back().constant_velocity_error > 0.1);  // and constant velocity is no model of it
}

TEST_CASE("a model's known error shows in the first step and grows along the episode", "[tools][imagined]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  const double push = 0.01;  // θ̇ a little faster every step
  const MisfitTruth model(physics, push, false);
  const auto steps = compare_imagined_episodes(model, *physics, env->spec(), *agent, pendulum_starts(16), 40);
  // One step from the true state: the difference is (0, push), RMS over the two entries.
  CHECK(steps[0].open_loop_error == Approx(push / std::sqrt(2.0)).epsilon(1e-9));
  CHECK(steps[0].closed_loop_error == Approx(push / std::sqrt(2.0)).epsilon(1e-9));
  CHECK(steps[0].closed_loop_median == Approx(push / std::sqrt(2.0)).epsilon(1e-9));
  CHECK(steps[19].open_loop_error > 5 * steps[0].open_loop_error);
  CHECK(steps[19].closed_loop_error > 5 * steps[0].closed_loop_error);
  CHECK(steps.back().return_error > 1e-3);
  CHECK(steps[0].reward_error == 0.0);  // its reward head is the true one on the real transitions
  CHECK(std::isnan(steps[0].left_range));  // no range given
  CHECK(std::isnan(steps[0].disagreement));  // one model, no members to disagree

  // θ̇ two faster every step (more than gravity and the torque can take off) leaves the starts' range (|θ̇| < 2, widened by half: < 4) within a few.
  const StateRange range = widened_range(pendulum_starts(16), 0.5);
  const auto fast = compare_imagined_episodes(MisfitTruth(physics, 2.0, false), *physics, env->spec(), *agent, pendulum_starts(16), 12, range);
  CHECK(fast[0].left_range < 1.0);
  CHECK(fast.back().left_range == 1.0);
  // Every episode left above θ̇'s range, the entry and the side the misfit pushes; none through θ.
  REQUIRE(fast.back().left_above.size() == 2);
  CHECK(fast.back().left_above[1] == 1.0);
  CHECK(fast.back().left_below[1] == 0.0);
  CHECK(fast.back().left_above[0] + fast.back().left_below[0] == 0.0);
  CHECK(fast[0].left_above[1] == fast[0].left_range);
  // Pushed the other way, every episode leaves below it.
  const auto backwards = compare_imagined_episodes(MisfitTruth(physics, -2.0, false), *physics, env->spec(), *agent, pendulum_starts(16), 12, range);
  CHECK(backwards.back().left_below[1] == 1.0);
  CHECK(steps[0].left_below.empty());  // no range given
}

TEST_CASE("an ensemble's disagreement along the imagined episodes is reported, zero where its members agree", "[tools][imagined]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  const auto same = make_model("{type: Ensemble, members: 3, member: {type: GroundTruth}}", *env);
  for (const ImaginedEpisodeStep& s : compare_imagined_episodes(*same, *physics, env->spec(), *agent, pendulum_starts(8), 5))
    CHECK(s.disagreement == 0.0);
  const auto untrained = make_model("{type: Ensemble, members: 3, member: {type: MLP, hidden: [16]}}", *env, 4);
  const auto steps = compare_imagined_episodes(*untrained, *physics, env->spec(), *agent, pendulum_starts(8), 5);
  CHECK(steps[0].disagreement > 0.0);  // differently initialised members
  CHECK(std::isfinite(steps[0].disagreement));
}

TEST_CASE("the share of imagined and real states that break a model's own physics is reported", "[tools][imagined]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  const at::Tensor starts = pendulum_starts(16);
  const auto steps = compare_imagined_episodes(BrokenWhereBackwards(physics), *physics, env->spec(), *agent, starts, 20);
  // Step 1 steps from the starts themselves.
  CHECK(steps[0].unphysical == Approx((starts.select(1, 1) <= 0).to(at::kDouble).mean().item<double>()));
  bool some = false;
  for (const ImaginedEpisodeStep& s : steps) {
    CHECK(s.unphysical == s.unphysical_real);  // the model's states are the simulator's
    some = some || (s.unphysical > 0 && s.unphysical < 1);
  }
  CHECK(some);
  CHECK(std::isnan(compare_imagined_episodes(GroundTruth(physics), *physics, env->spec(), *agent, starts, 2)[0].unphysical));
}

TEST_CASE("the model's response to the action is compared with the simulator's", "[tools][imagined]") {
  auto env = make_env("{type: Pendulum-v1}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  const at::Tensor starts = pendulum_starts(16);
  const ActionJacobianAgreement exact = compare_action_jacobians(GroundTruth(physics), *physics, env->spec(), *agent, starts);
  CHECK(exact.states == 16);
  CHECK(exact.relative_error < 1e-9);
  CHECK(exact.cosine == Approx(1.0));
  // An offset in the velocity leaves the response alone; half the action's effect is 50 % off, in
  // the same direction (half, not twice: Pendulum clips its torque); the opposite effect points
  // the other way.
  CHECK(compare_action_jacobians(MisfitTruth(physics, 0.3, false), *physics, env->spec(), *agent, starts).relative_error < 1e-9);
  const ActionJacobianAgreement half = compare_action_jacobians(ScaledAction(physics, 0.5), *physics, env->spec(), *agent, starts);
  CHECK(half.relative_error == Approx(0.5).epsilon(1e-6));
  CHECK(half.cosine == Approx(1.0));
  CHECK(compare_action_jacobians(ScaledAction(physics, -1.0), *physics, env->spec(), *agent, starts).cosine == Approx(-1.0));
}

TEST_CASE("a state range is the data's widened by a multiple of its extent, as Dyna's data bounds", "[tools][imagined]") {
  const StateRange r = widened_range(at::tensor({0.0, 1.0, 2.0, 1.0}, at::kDouble).reshape({2, 2}), 0.5);
  CHECK(r.low[0].item<double>() == -1.0);
  CHECK(r.high[0].item<double>() == 3.0);
  CHECK(r.low[1].item<double>() == Approx(1.0 - 5e-4));  // an extent of 0 still leaves a band
  CHECK(r.high[1].item<double>() == Approx(1.0 + 5e-4));
}

TEST_CASE("imagined ends follow the model's continue head, real ones the task's rule (Hopper)", "[tools][imagined][mujoco]") {
  auto env = make_env("{type: Hopper-v4, num_envs: 16}");
  const auto physics = physics_of(*env);
  auto agent = ppo_for(*env);
  // Healthy starts tilted forward and moving, so that most fall within the horizon.
  at::Tensor starts = env->reset(7).state.clone();
  starts.select(1, 8) += at::linspace(-1.0, 1.0, 16, at::kDouble);  // rooty's velocity
  const std::int64_t H = 100;
  const auto exact = compare_imagined_episodes(GroundTruth(physics), *physics, env->spec(), *agent, starts, H);
  const auto endless = compare_imagined_episodes(MisfitTruth(physics, 0.0, true), *physics, env->spec(), *agent, starts, H);
  REQUIRE(exact.back().real_alive < 0.5);  // most hoppers fell within the horizon
  REQUIRE(exact[0].real_alive == 1.0);
  double most_wrong = 0, alive_before = 1.0;
  for (std::int64_t t = 0; t < H; ++t) {
    CAPTURE(t);
    const ImaginedEpisodeStep &s = exact[static_cast<std::size_t>(t)], &e = endless[static_cast<std::size_t>(t)];
    CHECK(s.model_alive == s.real_alive);
    CHECK(s.return_error <= 1e-6);
    CHECK(e.model_alive == 1.0);
    CHECK(e.real_alive == s.real_alive);
    CHECK(s.fallen_running == 0.0);  // the true continue rule ends every fall
    // The endless model's hoppers that fell at this step (its states are the simulator's) run on.
    CHECK(e.fallen_running >= alive_before - s.real_alive - 1e-12);
    CHECK(std::isnan(s.unphysical));  // the simulator's equations have no margin to report
    if (alive_before > 0) {
      CHECK(s.continue_error == 0.0);
      CHECK(s.closed_loop_error <= 1e-9);
      most_wrong = std::max(most_wrong, e.continue_error);
    } else {  // nothing left to compare: no figure rather than a made-up one
      CHECK(std::isnan(s.continue_error));
      CHECK(std::isnan(s.closed_loop_error));
    }
    alive_before = s.real_alive;
  }
  CHECK(most_wrong > 0.0);  // the steps where a hopper fell and its model says it did not
  CHECK(endless.back().return_error > 0.1);  // it goes on collecting rewards after the falls
}

TEST_CASE("athletes world eval compares a run's model with the simulator and refuses a model-free run", "[tools][imagined][cli]") {
  const std::string source = ATHLETES_SOURCE_DIR;
  const auto dir = scratch_dir("world-eval");
  auto train = run_command(cli() + " train " + source + "/configs/dyna/sindy_pendulum.yaml runner.total_steps=2048 " +
                           "runner.report_every=2048 runner.eval_episodes=0 --run-dir " + (dir / "sindy").string());
  INFO(train.output);
  REQUIRE(train.exit_code == 0);
  const auto csv = dir / "steps.csv";
  auto eval = run_command(cli() + " world eval " + (dir / "sindy").string() + " --starts 8 --horizon 25 --csv " + csv.string());
  INFO(eval.output);
  REQUIRE(eval.exit_code == 0);
  CHECK_THAT(eval.output, Catch::Matchers::Contains("imagined episodes of Pendulum-v1 against the simulator: 8 start states"));
  CHECK_THAT(eval.output, Catch::Matchers::Contains("closed-loop"));
  CHECK_THAT(eval.output, Catch::Matchers::Contains("dx'/du, at the 8 start states (8 usable)"));
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  CHECK(header.rfind("step,real_alive,model_alive,diverged,left_range,open_loop_error,closed_loop_error", 0) == 0);
  CHECK_THAT(header, Catch::Matchers::Contains("continue_error,fallen_running,unphysical,unphysical_real"));
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  CHECK(rows == 25);

  auto ppo = run_command(cli() + " train " + source + "/configs/ppo/pendulum.yaml runner.total_steps=2048 " +
                         "runner.report_every=2048 runner.eval_episodes=0 --run-dir " + (dir / "ppo").string());
  REQUIRE(ppo.exit_code == 0);
  auto refused = run_command(cli() + " world eval " + (dir / "ppo").string());
  CHECK(refused.exit_code != 0);
  CHECK_THAT(refused.output, Catch::Matchers::Contains("no world model"));
  // Along another run's policy: in the same environment, the model-free run's; in another, refused.
  auto along = run_command(cli() + " world eval " + (dir / "sindy").string() + " --starts 4 --horizon 5 --policy-from " +
                           (dir / "ppo").string());
  INFO(along.output);
  CHECK(along.exit_code == 0);
  CHECK_THAT(along.output, Catch::Matchers::Contains("from the policy of " + (dir / "ppo").string()));
  auto cartpole = run_command(cli() + " train " + source + "/configs/ppo/cartpole.yaml runner.total_steps=1024 " +
                              "runner.report_every=1024 runner.eval_episodes=0 --run-dir " + (dir / "cartpole").string());
  REQUIRE(cartpole.exit_code == 0);
  auto mismatch = run_command(cli() + " world eval " + (dir / "sindy").string() + " --policy-from " + (dir / "cartpole").string());
  CHECK(mismatch.exit_code != 0);
  CHECK_THAT(mismatch.output, Catch::Matchers::Contains("acts in CartPole-v1, the model's in Pendulum-v1"));
}
