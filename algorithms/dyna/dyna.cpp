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
#include <torch/torch.h>

#include <chrono>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/collector.hpp"
#include "athletes/environment.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "environments/surrogate/surrogate_environment.hpp"

namespace athletes {

// When planning runs: every iteration (Alg. 3), or only while the world model's one-step error on
// the newest real transitions, measured before it is fitted to them, is below the
// constant-velocity predictor's: a model that lies teaches the agent its lies (measured: an LNNc
// whose mass matrix changed sign fitted worse than constant velocity, and PPO trained on its
// imagined returns of -100 while the real ones stayed at -1100).
ATHLETES_ENUM(PlanningGate, always, model_beats_constant_velocity)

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
    PlanningGate planning_gate = PlanningGate::always;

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
                                    derive_seed(ctx.seed, "planning"), std::nullopt};
    if (c.data_bounds_margin) o.data_bounds_margin = c.data_bounds_margin->value;
    surrogate_ = std::make_unique<SurrogateEnvironment>(world_, planning, ctx.physics, o);
    if (c.num_planning_steps > 0) planner_ = std::make_unique<Collector>(*surrogate_, c.num_planning_steps, ctx.device);
  }

  Decision act(const ActInput& input) override { return model_free_->act(input); }
  at::Tensor act_deterministic(const at::Tensor& observation) override { return model_free_->act_deterministic(observation); }
  const Actor* actor() const override { return model_free_->actor(); }
  DensePolicy dense_policy() const override { return model_free_->dense_policy(); }  // the agent that acts
  const WorldModel* world_model() const override { return world_.get(); }

  Metrics update(const Rollout& real, UpdateContext&) override {
    if (!real.states.defined()) throw std::invalid_argument("Dyna needs the generalised states of the environment it acts in");
    using clock = std::chrono::steady_clock;
    auto seconds = [](clock::time_point since) { return std::chrono::duration<double>(clock::now() - since).count(); };
    Metrics m;
    // D_off = trim(D_off ∪ D_on, capacity)
    if (real.size() > 0) {
      const Transitions fresh = transitions(real);
      if (buffer_.size() > 0) model_trusted_ = measure_model(fresh, m) || config_.planning_gate == PlanningGate::always;
      buffer_.append(fresh);
    }
    auto start = clock::now();
    merge_metrics(m, world_->update(buffer_, model_free_->actor()), "world_model");
    m["time.world_update"] = seconds(start);
    start = clock::now();
    if (config_.allow_update_from_real) {
      UpdateContext context{world_.get()};
      merge_metrics(m, model_free_->update(real, context), "model_free_agent");
    }
    m["time.real_update"] = seconds(start);
    if (planner_ && iterations_ >= config_.warmup_iterations && buffer_.size() > 0) {
      if (model_trusted_) plan(m);
      m["planning.skipped"] = model_trusted_ ? 0.0 : 1.0;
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
  }

  void load(const TensorMap& in, const std::string& prefix) override {
    world_->load(in, prefix + "world_model.");
    model_free_->load(in, prefix + "model_free_agent.");
    buffer_.load(in, prefix + "buffer.");
    surrogate_->load(in, prefix + "planning_env.");
    iterations_ = require(in, prefix + "iterations").item<std::int64_t>();
    model_trusted_ = require(in, prefix + "model_trusted").item<std::int64_t>() != 0;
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

  // The world model's one-step error on real data it has not been fitted to yet, beside the
  // constant-velocity predictor's (x' = (q + δt q̇, q̇)): RMS over the state, angles wrapped.
  // True when the model's is the smaller.
  bool measure_model(const Transitions& fresh, Metrics& m) const {
    torch::NoGradGuard no_grad;
    const std::int64_t N = static_cast<std::int64_t>(spec_.coordinates.size());
    const at::Tensor predicted = world_->dynamics(fresh.x, fresh.u, model_free_->actor()).to(at::kCPU, at::kDouble);
    const at::Tensor q = fresh.x.narrow(1, 0, N), v = fresh.x.narrow(1, N, N);
    const at::Tensor constant_velocity = at::cat({q + spec_.dt * v, v}, 1);
    const double model = wrap_angles(predicted - fresh.x_next, spec_.coordinates).pow(2).mean().sqrt().item<double>();
    const double baseline = wrap_angles(constant_velocity - fresh.x_next, spec_.coordinates).pow(2).mean().sqrt().item<double>();
    m["world_model.fresh_rmse"] = model;
    m["world_model.fresh_rmse_constant_velocity"] = baseline;
    return model < baseline;  // false for a non-finite error too
  }

  // A rollout of the model-free agent in the world model, from states drawn from D_off, then its
  // update on it. The real rollout is the runner's and is not touched.
  void plan(Metrics& m) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    surrogate_->set_start_states(buffer_.all().x);
    planner_->start(surrogate_->reset(derive_seed(ctx_.seed, "planning") + static_cast<std::uint64_t>(iterations_)), *model_free_);
    double imagined_return = 0;
    std::int64_t imagined_episodes = 0;
    while (!planner_->rollout().full()) {
      throw_if_interrupted();
      const StepResult& r = planner_->step(*model_free_);
      const auto done = r.terminated.logical_or(r.truncated);
      imagined_episodes += done.sum().item<std::int64_t>();
      imagined_return += at::where(done, r.episode_return, at::zeros_like(r.episode_return)).sum().item<double>();
    }
    m["time.planning_rollout"] = std::chrono::duration<double>(clock::now() - start).count();
    const auto update_start = clock::now();
    UpdateContext imagined{world_.get()};
    merge_metrics(m, model_free_->update(planner_->rollout(), imagined), "model_free_agent.planning");
    m["time.planning_update"] = std::chrono::duration<double>(clock::now() - update_start).count();
    m["planning.episodes"] = static_cast<double>(imagined_episodes);
    if (imagined_episodes > 0) m["planning.return_mean"] = imagined_return / static_cast<double>(imagined_episodes);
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
};

ATHLETES_REGISTER(Agent, Dyna, "Dyna");

}  // namespace athletes
