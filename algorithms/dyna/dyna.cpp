// Dyna (thesis Alg. 3, 6, 7): a world model fitted to real transitions, and any model-free agent
// (PPO, another Dyna, a plugin) trained on real data and on rollouts planned in the model.
//
//   D_off = {}
//   for each iteration:
//     D_on  = collect(agent, real_env, T steps × B envs)       (the runner's rollout)
//     D_off = trim(D_off ∪ D_on, capacity)
//     world.update(agent, D_off)
//     if allow_update_from_real: agent.update(world, D_on)
//     D_im  = collect(agent, surrogate(world), num_planning_steps × planning_batch_size)
//     agent.update(world, D_im)                                (planning: a rollout of its own)
//
// Planning starts from states drawn from D_off; imagined rewards and terminations are the world
// model's (Alg. 6), only the time limit is the real environment's by default; imagined episodes
// also end outside the state bounds. The planning collector hands the acting policy to the
// surrogate, so a full-mode LNNc plans with the dynamics it was fitted with.
// With `world_update_every: k` (MBPO, an off-policy agent updating every real step) the fit and
// the planning after it run every k real steps; the agent's update on real data every time.
#include <torch/torch.h>

#include <chrono>
#include <cmath>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/collector.hpp"
#include "athletes/environment.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/progress.hpp"
#include "athletes/world_model.hpp"
#include "environments/surrogate/surrogate_environment.hpp"

namespace athletes {

// When planning runs: every iteration (Alg. 3), or only while the world model's one-step error on
// the newest real transitions, measured before it is fitted to them, is below the
// constant-velocity predictor's: a model that lies teaches the agent its lies (measured: an LNNc
// whose mass matrix changed sign fitted worse than constant velocity, and PPO trained on its
// imagined returns of -100 while the real ones stayed at -1100).
ATHLETES_ENUM(PlanningGate, always, model_beats_constant_velocity)

// The length of branched imagined episodes by iteration (MBPO: 1 → 15 between epochs 20 and 100).
struct BranchSchedule {
  config::Bounded<std::int64_t, 1, 100000> from = 1;
  config::Bounded<std::int64_t, 1, 100000> to = 1;
  config::Bounded<std::int64_t, 0, 1000000> first_iteration = 0;  // `from` up to here
  config::Bounded<std::int64_t, 0, 1000000> last_iteration = 0;   // `to` from here on

  std::int64_t at(std::int64_t iteration) const {
    if (iteration <= first_iteration || last_iteration <= first_iteration) return iteration <= first_iteration ? from : to;
    if (iteration >= last_iteration) return to;
    const double f = static_cast<double>(iteration - first_iteration) / static_cast<double>(last_iteration - first_iteration);
    return from + static_cast<std::int64_t>(std::floor(f * static_cast<double>(to - from)));
  }
};

// Full trust at or below `full`, none at or above `none`, linear between (and none for an error
// that is not a number).
struct TrustRamp {
  config::Bounded<double, 0.0, 1e9> full = 0.0;
  config::Bounded<double, 0.0, 1e9> none = 1.0;

  double at(double error) const {
    if (!std::isfinite(error) || error >= none) return 0.0;
    if (error <= full) return 1.0;
    return (none - error) / (none - full);
  }
};

// Imagined data weighted by how far the model can be trusted now: the update on a planning
// rollout takes its learning rates times w, the product of the ramps at the world model's errors
// on the newest real transitions, measured before it is fitted to them; at w = 0 no planning.
struct ImaginedDataTrust {
  std::optional<TrustRamp> state_error;   // the one-step RMS error ÷ the constant-velocity predictor's
  std::optional<TrustRamp> reward_error;  // the reward head's RMS error ÷ the real rewards' RMS
};

class Dyna final : public Agent {
 public:
  struct Config {
    Spec<WorldModel> world_model = "LNNc";
    Spec<Agent> model_free_agent = "PPO";
    bool allow_update_from_real = true;
    config::Bounded<std::int64_t, 0, 100000000> num_planning_steps = 800;  // the planning rollout's length
    config::Bounded<std::int64_t, 1, 1000000> planning_batch_size = 32;
    config::Bounded<std::int64_t, 0, 1000000000> capacity = 50000;  // of D_off (0: unbounded); Reading: total_steps
    config::Bounded<std::int64_t, 0, 1000000> warmup_iterations = 0;  // iterations before planning starts
    // Alg. 6: imagined rewards and terminations come from the learned heads. Borrowing the real
    // ones (`borrow.reward`, `borrow.termination`) is another algorithm: it knows the true reward.
    Borrowing borrow = Borrowing{false, false, true, false};
    bool end_outside_bounds = true;
    // Also truncate imagined episodes leaving the replay data's range widened by this multiple of
    // its extent (for states without natural bounds, MuJoCo's); unset: the spec's bounds only.
    std::optional<config::Bounded<double, 0.0, 1000.0>> data_bounds_margin;
    std::optional<std::int64_t> planning_episode_steps;  // when the time limit is not borrowed
    // MBPO's branched rollouts: with `borrow.time_limit: false`, imagined episodes of k steps from
    // real states, k growing linearly from `from` to `to` between these iterations.
    std::optional<BranchSchedule> branch_length;
    PlanningGate planning_gate = PlanningGate::always;
    // A fit after which the model's one-step error on the newest real transitions -- which it was
    // just fitted to -- is above this multiple of its error on them before is undone (the model's
    // whole state, its optimiser's too): the gate above judges the model before its fit, so a fit
    // that diverges would otherwise be planned in at once (measured on LBPO Hopper: a fit's loss
    // jumping from 0.03 to 154 in the report where the policy fell from 1,098 to 148). Not 1: a
    // fit of 100 SGD steps over a large buffer moves the error on 2,048 of its rows either way
    // (at 1, 30-100 % of LBPO Hopper's fits were undone). The first fit, with nothing measured
    // before it, is kept.
    std::optional<config::Bounded<double, 1.0, 1e9>> reject_fits_worse_by;
    ImaginedEpisodeGuards guards;
    std::optional<ImaginedDataTrust> trust;  // unset: imagined data counts as real data does
    // Real steps between the world model's fits and the planning that follows them (MBPO's
    // model_train_freq: an off-policy agent updates every step, the model every 250); unset:
    // at every update. The agent's update on real data runs every time.
    std::optional<config::Bounded<std::int64_t, 1, 1000000000>> world_update_every;

    std::optional<config::Invalid> invalid() const {
      if (branch_length && borrow.time_limit)
        return config::Invalid{"branch_length", "branched rollouts need `borrow.time_limit: false` (their length is the time limit)"};
      if (trust) {
        if (trust->state_error && trust->state_error->none <= trust->state_error->full)
          return config::Invalid{"trust.state_error.none", "a number above `full` (trust falls from full to none between them)"};
        if (trust->reward_error && trust->reward_error->none <= trust->reward_error->full)
          return config::Invalid{"trust.reward_error.none", "a number above `full` (trust falls from full to none between them)"};
      }
      return std::nullopt;
    }

    static std::optional<std::string> retired(std::string_view key) {
      if (key == "rollout_steps")
        return "the real rollout's length is the runner's (runner.rollout_steps); the planning rollout's is num_planning_steps";
      return std::nullopt;
    }
  };

  Dyna(const Config& c, BuildContext& ctx) : config_(c), ctx_(ctx), buffer_(c.capacity) {
    if (!ctx.env) throw std::invalid_argument("Dyna needs the environment's spaces (build it with an environment)");
    if (ctx.env->coordinates.size() == 0)
      throw std::invalid_argument("Dyna needs a physical environment (generalised coordinates); " + ctx.env->id + " has none");
    spec_ = *ctx.env;
    BuildContext w = ctx.child("world_model");
    world_ = c.world_model.build(w);
    BuildContext a = ctx.child("model_free_agent");
    model_free_ = c.model_free_agent.build(a);
    EnvironmentSpec planning = spec_;
    planning.num_envs = c.planning_batch_size;
    SurrogateEnvironment::Options o{c.borrow, c.end_outside_bounds, c.planning_episode_steps, Precision::float64, ctx.device,
                                    derive_seed(ctx.seed, "planning"), std::nullopt, c.guards};
    if (c.data_bounds_margin) o.data_bounds_margin = c.data_bounds_margin->value;
    surrogate_ = std::make_unique<SurrogateEnvironment>(world_, planning, ctx.physics, o);
    if (c.num_planning_steps > 0) planner_ = std::make_unique<Collector>(*surrogate_, c.num_planning_steps, ctx.device);
  }

  Decision act(const ActInput& input) override { return model_free_->act(input); }
  at::Tensor act_deterministic(const at::Tensor& observation) override { return model_free_->act_deterministic(observation); }
  const Actor* actor() const override { return model_free_->actor(); }
  DensePolicy dense_policy() const override { return model_free_->dense_policy(); }  // the agent that acts
  const WorldModel* world_model() const override { return world_.get(); }

  Metrics update(const Rollout& real, UpdateContext& outer) override {
    if (!real.states.defined()) throw std::invalid_argument("Dyna needs the generalised states of the environment it acts in");
    using clock = std::chrono::steady_clock;
    auto seconds = [](clock::time_point since) { return std::chrono::duration<double>(clock::now() - since).count(); };
    Metrics m;
    progress_ = outer.progress;
    steps_since_fit_ += real.size() * real.envs();
    const bool fit = !config_.world_update_every || steps_since_fit_ >= config_.world_update_every->value;
    // D_off = trim(D_off ∪ D_on, capacity)
    Transitions fresh;
    std::optional<double> error_before_fit;
    if (real.size() > 0) {
      fresh = transitions(real);
      if (fit && buffer_.size() > 0) {
        const OneStepErrors e = one_step_errors(fresh);
        error_before_fit = e.model;
        model_trusted_ = judge_model(fresh, e, m) || config_.planning_gate == PlanningGate::always;
      }
      buffer_.append(fresh);
      m["real.reward_per_step"] = fresh.reward.mean().item<double>();
    }
    auto start = clock::now();
    if (fit) {
      TensorMap before;
      const bool judged = config_.reject_fits_worse_by && error_before_fit;
      if (judged) world_->save(before, "");
      merge_metrics(m, world_->update(buffer_, model_free_->actor()), "world_model");
      if (judged) {
        const double after = one_step_errors(fresh).model;
        const bool worse = !(after <= config_.reject_fits_worse_by->value * *error_before_fit);  // so is a non-finite one
        if (worse) world_->load(before, "");
        m["world_model.fresh_rmse_after_fit"] = after;
        m["world_model.fit_rejected"] = worse ? 1.0 : 0.0;
      }
      steps_since_fit_ = 0;
    }
    m["time.world_update"] = seconds(start);
    start = clock::now();
    if (config_.allow_update_from_real) {
      UpdateContext context = update_context(false);
      merge_metrics(m, model_free_->update(real, context), "model_free_agent");
    }
    m["time.real_update"] = seconds(start);
    if (fit && planner_ && iterations_ >= config_.warmup_iterations && buffer_.size() > 0) {
      const bool planning = model_trusted_ && trust_ > 0.0;
      if (planning) plan(m);
      m["planning.skipped"] = planning ? 0.0 : 1.0;
      if (config_.trust) m["planning.trust"] = trust_;
    }
    m["buffer_size"] = static_cast<double>(buffer_.size());
    ++iterations_;
    return m;
  }

  void save(TensorMap& out, const std::string& prefix) const override {
    world_->save(out, prefix + "world_model.");
    model_free_->save(out, prefix + "model_free_agent.");
    buffer_.save(out, prefix + "buffer.");
    surrogate_->save(out, prefix + "planning_env.");
    out[prefix + "iterations"] = at::scalar_tensor(iterations_, at::kLong);
    out[prefix + "model_trusted"] = at::scalar_tensor(static_cast<std::int64_t>(model_trusted_), at::kLong);
    out[prefix + "trust"] = at::scalar_tensor(trust_, at::kDouble);
    out[prefix + "steps_since_fit"] = at::scalar_tensor(steps_since_fit_, at::kLong);
  }

  void load(const TensorMap& in, const std::string& prefix) override {
    world_->load(in, prefix + "world_model.");
    model_free_->load(in, prefix + "model_free_agent.");
    buffer_.load(in, prefix + "buffer.");
    surrogate_->load(in, prefix + "planning_env.");
    iterations_ = require(in, prefix + "iterations").item<std::int64_t>();
    model_trusted_ = require(in, prefix + "model_trusted").item<std::int64_t>() != 0;
    const auto trust = in.find(prefix + "trust");  // absent from checkpoints before `trust`
    trust_ = trust == in.end() ? 1.0 : trust->second.item<double>();
    const auto since = in.find(prefix + "steps_since_fit");  // absent before `world_update_every`
    steps_since_fit_ = since == in.end() ? 0 : since->second.item<std::int64_t>();
  }

 private:
  // The rollout's transitions x --u--> x' (the state each step reached, before any auto-reset),
  // time-major.
  Transitions transitions(const Rollout& r) const {
    const std::int64_t T = r.size(), B = r.envs();
    auto rows = [&](const at::Tensor& x) { return x.narrow(0, 0, T).reshape({T * B, -1}).to(at::kCPU); };
    const at::Tensor applied = r.applied_actions.narrow(0, 0, T).to(at::kCPU);
    const at::Tensor actions = spec_.action_space.is_discrete() ? applied.reshape({T * B}) : applied.reshape({T * B, -1});
    const at::Tensor u = physical_input(spec_, actions).to(at::kDouble).reshape({T * B, -1});
    return {rows(r.states).clone(), u, rows(r.next_states).clone(), r.rewards.narrow(0, 0, T).reshape({T * B}).to(at::kCPU, at::kDouble).clone(),
            (1.0 - r.terminated.narrow(0, 0, T).reshape({T * B}).to(at::kCPU, at::kDouble))};
  }

  // The world model's one-step error on real transitions beside the constant-velocity
  // predictor's (x' = (q + δt q̇, q̇)): RMS over the state, angles wrapped.
  struct OneStepErrors {
    double model, baseline;
  };
  OneStepErrors one_step_errors(const Transitions& fresh) const {
    torch::NoGradGuard no_grad;
    const std::int64_t N = static_cast<std::int64_t>(spec_.coordinates.size());
    const at::Tensor predicted = world_->dynamics(fresh.x, fresh.u, model_free_->actor()).to(at::kCPU, at::kDouble);
    const at::Tensor q = fresh.x.narrow(1, 0, N), v = fresh.x.narrow(1, N, N);
    const at::Tensor constant_velocity = at::cat({q + spec_.dt * v, v}, 1);
    return {wrap_angles(predicted - fresh.x_next, spec_.coordinates).pow(2).mean().sqrt().item<double>(),
            wrap_angles(constant_velocity - fresh.x_next, spec_.coordinates).pow(2).mean().sqrt().item<double>()};
  }

  // The model judged on real data it has not been fitted to yet (its errors `e` there): true when
  // its error is below constant velocity's. With `trust`, the trust in imagined data follows.
  bool judge_model(const Transitions& fresh, const OneStepErrors& e, Metrics& m) {
    torch::NoGradGuard no_grad;
    const double model = e.model, baseline = e.baseline;
    m["world_model.fresh_rmse"] = model;
    m["world_model.fresh_rmse_constant_velocity"] = baseline;
    if (config_.trust) {
      double w = 1.0;
      if (config_.trust->state_error) w *= config_.trust->state_error->at(model / baseline);
      if (config_.trust->reward_error) {
        const at::Tensor r = world_->reward(fresh.x, fresh.u, fresh.x_next).to(at::kCPU, at::kDouble).reshape({-1});
        const double error = (r - fresh.reward).pow(2).mean().sqrt().item<double>();
        const double scale = std::max(fresh.reward.pow(2).mean().sqrt().item<double>(), 1e-8);
        m["world_model.fresh_reward_error"] = error / scale;
        w *= config_.trust->reward_error->at(error / scale);
      }
      trust_ = w;
    }
    return model < baseline;  // false for a non-finite error too
  }

  // What the model-free agent's updates are told: the world model, whether the gate trusts it,
  // the range of the states in D_off (where the model was fitted) and the run's progress.
  UpdateContext update_context(bool imagined) const {
    UpdateContext c{world_.get(), imagined, model_trusted_};
    c.progress = progress_;
    if (buffer_.size() > 0) {
      const Transitions& d = buffer_.all();
      c.support_low = at::minimum(std::get<0>(d.x.min(0)), std::get<0>(d.x_next.min(0)));
      c.support_high = at::maximum(std::get<0>(d.x.max(0)), std::get<0>(d.x_next.max(0)));
    }
    return c;
  }

  // A rollout of the model-free agent in the world model, from states drawn from D_off, then its
  // update on it. The real rollout is the runner's and is not touched. Beside it, what the
  // imagined episodes were like: how they ended, their reward per step (beside the real one), the
  // share of their states outside D_off's range.
  void plan(Metrics& m) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    const Transitions& data = buffer_.all();
    surrogate_->set_start_states(data.x);
    surrogate_->set_data_ranges(data.reward.min().item<double>(), data.reward.max().item<double>(),
                                (data.continues < 0.5).any().item<bool>());
    if (config_.branch_length) {
      const std::int64_t k = config_.branch_length->at(iterations_);
      surrogate_->set_max_episode_steps(k);
      m["planning.branch_length"] = static_cast<double>(k);
    }
    planner_->start(surrogate_->reset(derive_seed(ctx_.seed, "planning") + static_cast<std::uint64_t>(iterations_)), *model_free_);
    surrogate_->take_end_counts();
    double imagined_return = 0;
    std::int64_t imagined_episodes = 0;
    Progress progress("planning", planner_->rollout().steps(), "imagined steps");
    while (!planner_->rollout().full()) {
      throw_if_interrupted();
      progress.advance(planner_->rollout().size());
      const StepResult& r = planner_->step(*model_free_);
      const auto done = r.terminated.logical_or(r.truncated);
      imagined_episodes += done.sum().item<std::int64_t>();
      imagined_return += at::where(done, r.episode_return, at::zeros_like(r.episode_return)).sum().item<double>();
    }
    m["time.planning_rollout"] = std::chrono::duration<double>(clock::now() - start).count();
    const Rollout& rollout = planner_->rollout();
    const UpdateContext context = update_context(true);
    {
      const at::Tensor x = rollout.next_states.narrow(0, 0, rollout.size()).reshape({-1, context.support_low.size(0)});
      const at::Tensor low = context.support_low.to(x.options()), high = context.support_high.to(x.options());
      m["planning.outside_support"] = (x < low).logical_or(x > high).any(1).to(at::kDouble).mean().item<double>();
      m["planning.reward_per_step"] = rollout.rewards.narrow(0, 0, rollout.size()).to(at::kDouble).mean().item<double>();
      const ImaginedEnds ends = surrogate_->take_end_counts();
      m["planning.ends.time_limit"] = static_cast<double>(ends.time_limit);
      m["planning.ends.bounds"] = static_cast<double>(ends.bounds);
      m["planning.ends.terminated"] = static_cast<double>(ends.terminated);
      m["planning.ends.diverged"] = static_cast<double>(ends.diverged);
      m["planning.ends.uncertain"] = static_cast<double>(ends.uncertain);
      if (config_.data_bounds_margin) report_bounds_exits(ends, m);
      if (ends.disagreement_count > 0) m["planning.disagreement"] = ends.mean_disagreement();
      m["planning.reward_outside_data"] = static_cast<double>(ends.rewards_outside_data) / static_cast<double>(rollout.size() * rollout.envs());
    }
    const auto update_start = clock::now();
    UpdateContext imagined = context;
    imagined.trust = trust_;
    merge_metrics(m, model_free_->update(rollout, imagined), "model_free_agent.planning");
    m["time.planning_update"] = std::chrono::duration<double>(clock::now() - update_start).count();
    m["planning.episodes"] = static_cast<double>(imagined_episodes);
    // Only the episodes that ended: earlier ends raise it by themselves (reward_per_step does not).
    if (imagined_episodes > 0) m["planning.return_mean"] = imagined_return / static_cast<double>(imagined_episodes);
  }

  // planning.ends.bounds_through.<entry>: which of the state's entries the bounds exits left through.
  void report_bounds_exits(const ImaginedEnds& ends, Metrics& m) const {
    const Coordinates& coordinates = spec_.coordinates;
    const std::size_t n = coordinates.size();
    for (std::size_t e = 0; e < 2 * n; ++e) {
      const std::string name = e < n ? coordinates.names[e] : coordinates.names[e - n] + "_dot";
      m["planning.ends.bounds_through." + name] = e < ends.bounds_through.size() ? static_cast<double>(ends.bounds_through[e]) : 0.0;
    }
  }

  Config config_;
  BuildContext ctx_;
  EnvironmentSpec spec_;
  std::shared_ptr<WorldModel> world_;
  std::unique_ptr<Agent> model_free_;
  std::unique_ptr<SurrogateEnvironment> surrogate_;
  std::unique_ptr<Collector> planner_;  // null without planning
  TransitionBuffer buffer_;
  std::int64_t iterations_ = 0;
  bool model_trusted_ = true;  // by the planning gate, after the last measurement
  double trust_ = 1.0;         // in imagined data (`trust`), after the last measurement
  double progress_ = 0.0;      // the run's, as the runner gave it to this update
  std::int64_t steps_since_fit_ = 0;  // real steps since the world model's last fit
};

ATHLETES_REGISTER(Agent, Dyna, "Dyna");

}  // namespace athletes
