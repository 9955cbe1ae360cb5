// The multi-step (rollout) loss of a learned world model's fit (training.rollout_steps): which
// recorded rows follow which (transition_chains.hpp), the loss as the mean error of the model
// rolled out on its own predictions, and a fit that uses it.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>
#include <map>

#include "athletes/state_range.hpp"
#include "athletes/transition_buffer.hpp"
#include "support/environments.hpp"
#include "support/world_models.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/random_transitions.hpp"
#include "worlds/common/transition_chains.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

// Row r = t·B + e of random_transitions: environment e's step t.
std::int64_t expected_successor(const Transitions& d, std::int64_t r, std::int64_t B, std::int64_t steps, std::int64_t time_limit) {
  const std::int64_t t = r / B;
  if (t + 1 == steps) return -1;                                     // the end of the data
  if (d.continues[r].item<double>() < 0.5) return -1;                // terminated
  if (time_limit > 0 && (t + 1) % time_limit == 0) return -1;        // truncated: the next row is a reset
  return r + B;
}

LearnedWorld& learned(WorldModel& m) { return dynamic_cast<LearnedWorld&>(m); }

// Pendulum's one-step changes, θ's wrapped, divided by their spread: the fit's normalised error.
at::Tensor pendulum_error(const at::Tensor& predicted, const at::Tensor& target, const at::Tensor& scale) {
  at::Tensor d = predicted - target;
  d.select(1, 0).copy_(at::atan2(at::sin(d.select(1, 0)), at::cos(d.select(1, 0))));
  return d / scale;
}

}  // namespace

TEST_CASE("successor_rows links each recorded step to its episode's next one", "[worlds][rollout]") {
  SECTION("terminations (CartPole), in other orders of the rows, and a missing row") {
    const std::int64_t B = 4, steps = 80;
    auto env = make_env("{type: CartPole-v1, num_envs: 4}");
    const Transitions d = random_transitions(*env, steps, 5);
    REQUIRE((d.continues < 0.5).sum().item<std::int64_t>() >= 4);  // random actions drop the pole within 80 steps
    const at::Tensor next = successor_rows(d);
    std::int64_t linked = 0;
    for (std::int64_t r = 0; r < d.size(); ++r) {
      INFO("row " << r);
      CHECK(next[r].item<std::int64_t>() == expected_successor(d, r, B, steps, 0));
      linked += next[r].item<std::int64_t>() >= 0;
    }
    CHECK(linked > d.size() / 2);
    // The environments' rows one after the other instead of step by step: the same links, by
    // state, not by position.
    const at::Tensor order = at::arange(d.size(), at::kLong).reshape({steps, B}).t().reshape({-1});
    const at::Tensor shuffled = successor_rows(d.rows(order));
    at::Tensor position = at::empty_like(order);
    position.index_copy_(0, order, at::arange(d.size(), at::kLong));
    for (std::int64_t i = 0; i < d.size(); ++i) {
      const std::int64_t r = order[i].item<std::int64_t>(), s = next[r].item<std::int64_t>();
      const std::int64_t got = shuffled[i].item<std::int64_t>();
      CHECK(got == (s < 0 ? -1 : position[s].item<std::int64_t>()));
    }
    // Rows drawn at random (an ensemble member's bootstrap): each still finds its successor.
    const at::Tensor drawn = at::randperm(d.size(), at::kLong);
    const at::Tensor random = successor_rows(d.rows(drawn));
    at::Tensor where = at::empty_like(drawn);
    where.index_copy_(0, drawn, at::arange(d.size(), at::kLong));
    for (std::int64_t i = 0; i < d.size(); ++i) {
      const std::int64_t s = next[drawn[i].item<std::int64_t>()].item<std::int64_t>();
      CHECK(random[i].item<std::int64_t>() == (s < 0 ? -1 : where[s].item<std::int64_t>()));
    }
    // A row that was not recorded (the buffer refuses non-finite ones) cuts its predecessor's link.
    const std::int64_t dropped = 2 * B + 1;
    const at::Tensor rest = at::cat({at::arange(dropped, at::kLong), at::arange(dropped + 1, d.size(), at::kLong)});
    const at::Tensor cut = successor_rows(d.rows(rest));
    CHECK(cut[dropped - B].item<std::int64_t>() == -1);
    CHECK(cut[0].item<std::int64_t>() == B);
  }
  SECTION("time limits (Pendulum's 200 steps): a truncated episode's last step has no successor") {
    const std::int64_t B = 2, steps = 205;
    auto env = make_env("{type: Pendulum-v1, num_envs: 2}");
    const Transitions d = random_transitions(*env, steps, 7);
    const at::Tensor next = successor_rows(d);
    for (std::int64_t r = 0; r < d.size(); ++r) {
      INFO("row " << r);
      CHECK(next[r].item<std::int64_t>() == expected_successor(d, r, B, steps, 200));
    }
  }
}

TEST_CASE("the rollout loss is the mean error of the model rolled out on its own predictions", "[worlds][rollout]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 4}");
  const Transitions d = random_transitions(*env, 210, 3);  // 4 time-limit cuts at step 200
  const std::string model = "{type: MLP, hidden: [32, 32], training: {num_sgd_iters: 20, batch_size: 64, weight_decay: 0.0";
  // Starts near the data's end and at the time limit, where rollouts are cut short, and inside.
  // and where a recorded step reached the data's extremes, past which a prediction may go.
  const at::Tensor extremes = at::cat({d.x_next.argmax(0), d.x_next.argmin(0)});
  const at::Tensor starts = at::cat({at::tensor({0L, 5L, 398L, 399L, 792L, 797L, 830L, 837L, 838L, 839L}, at::kLong), extremes});
  // The fit's scale of each state dimension: the spread of the wrapped one-step changes.
  const at::Tensor scale = pendulum_error(d.x_next, d.x, at::ones({2}, at::kDouble)).std(0).clamp_min(1e-6);

  auto one = make_model(model + "}}", *env, 11);
  const std::optional<double> one_step = learned(*one).rollout_loss(d, starts);
  REQUIRE(one_step);
  const at::Tensor first = learned(*one).dynamics(d.x.index_select(0, starts), d.u.index_select(0, starts), nullptr).to(at::kDouble);
  const Transitions at_starts = d.rows(starts);
  CHECK(*one_step == Approx(pendulum_error(first, at_starts.x_next, scale).pow(2).mean().item<double>()).epsilon(1e-4));

  std::map<std::pair<std::int64_t, double>, std::int64_t> reached;  // (H, margin) → error terms
  for (const std::int64_t H : {2L, 5L}) {
    for (const double margin : {0.0, 0.5}) {
      INFO("rollout_steps " << H << ", rollout_range_margin " << margin);
      // The same initial parameters as `one`.
      auto rolled = make_model(model + ", rollout_steps: " + std::to_string(H) + ", rollout_range_margin: " + std::to_string(margin) + "}}", *env, 11);
      const std::optional<double> loss = learned(*rolled).rollout_loss(d, starts);
      REQUIRE(loss);
      // By hand: each start's rollout along its episode's recorded actions, its own states fed
      // back while they stay within the data's range widened by the margin.
      const at::Tensor next = successor_rows(d);
      const StateRange range = widened_range(at::cat({d.x, d.x_next}), margin);
      double sum = 0;
      std::int64_t terms = 0;
      for (std::int64_t i = 0; i < starts.size(0); ++i) {
        std::int64_t r = starts[i].item<std::int64_t>();
        at::Tensor x = d.x.narrow(0, r, 1);
        for (std::int64_t k = 0; k < H && r >= 0; ++k) {
          x = learned(*rolled).dynamics(x, d.u.narrow(0, r, 1), nullptr).to(at::kDouble);
          sum += pendulum_error(x, d.x_next.narrow(0, r, 1), scale).pow(2).sum().item<double>();
          terms += 2;
          const bool inside = x.ge(range.low.to(at::kFloat).to(at::kDouble)).logical_and(x.le(range.high.to(at::kFloat).to(at::kDouble))).all().item<bool>();
          r = inside ? next[r].item<std::int64_t>() : -1;
        }
      }
      reached[{H, margin}] = terms;
      CHECK(terms > 2 * starts.size(0));       // some rollouts went on
      CHECK(terms < 2 * H * starts.size(0));   // and some were cut: at the data's end, at the time limit
      CHECK(*loss == Approx(sum / static_cast<double>(terms)).epsilon(1e-4));
      CHECK(*loss != Approx(*one_step).epsilon(1e-3));
    }
  }
  // Some of the untrained model's rollouts leave the data's own range (margin 0) before 5 steps.
  CHECK(reached.at({5, 0.0}) < reached.at({5, 0.5}));
}

TEST_CASE("a fit with the rollout loss reports how far its rollouts reach and rolls out closer than a one-step fit", "[worlds][rollout]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 8}");
  TransitionBuffer buffer;
  buffer.append(random_transitions(*env, 100, 17));
  const Transitions& d = buffer.all();
  const at::Tensor starts = at::arange(0, d.size(), 7, at::kLong);
  const std::string model = "{type: MLP, hidden: [32, 32], training: {num_sgd_iters: 200, batch_size: 64, lr: 1.0e-3, rollout_steps: ";
  auto rolled = make_model(model + "8}}", *env, 2);
  auto one_step = make_model(model + "1}}", *env, 2);
  const double before = *learned(*rolled).rollout_loss(d, starts);
  const Metrics m = rolled->update(buffer, nullptr);
  one_step->update(buffer, nullptr);
  // 100 steps an episode of the buffer: a rollout from a row of its last 7 steps is cut short.
  REQUIRE(m.count("rollout_length"));
  CHECK(m.at("rollout_length") > 7.5);
  CHECK(m.at("rollout_length") < 8.0);
  CHECK(m.at("non_finite_rows") == 0);
  const double after = *learned(*rolled).rollout_loss(d, starts);
  auto judge = make_model(model + "8}}", *env, 2);  // the same 8-step loss, of the one-step fit's model
  TensorMap saved;
  one_step->save(saved, "w.");
  judge->load(saved, "w.");
  const double one_step_after = *learned(*judge).rollout_loss(d, starts);
  INFO("8-step loss before " << before << ", after the 8-step fit " << after << ", after the one-step fit " << one_step_after);
  CHECK(after < 0.2 * before);
  CHECK(after < one_step_after);
}
