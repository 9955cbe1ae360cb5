// Dyna (thesis Alg. 3, 6, 7): a world model fitted to real transitions, and any model-free agent
// (PPO, another Dyna, a plugin) trained on real data and on rollouts planned in the model.
//
//   D_off = {}
//   for each iteration:
//     D_on  = collect(agent, real_env, T steps × B envs)       (step(), driven by the runner)
//     D_off = trim(D_off ∪ D_on, capacity)
//     world.update(agent, D_off)
//     if allow_update_from_real: agent.update(world, D_on)
//     D_im  = collect(agent, surrogate(world), num_planning_steps × planning_batch_size)
//     agent.update(world, D_im)                                (planning)
//
// Planning starts from states drawn from D_off and borrows reward, termination and time limit
// from the real environment by default; imagined episodes also end outside the state bounds.
#include <torch/torch.h>

#include <chrono>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/environment.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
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
    config::Bounded<std::int64_t, 1, 1000000> rollout_steps = 50;  // T: real steps per env per iteration
    bool allow_update_from_real = true;
    config::Bounded<std::int64_t, 0, 100000000> num_planning_steps = 800;
    config::Bounded<std::int64_t, 1, 1000000> planning_batch_size = 32;
    config::Bounded<std::int64_t, 0, 1000000000> capacity = 50000;  // of D_off (0: unbounded); Reading: total_steps
    config::Bounded<std::int64_t, 0, 1000000> warmup_iterations = 0;  // iterations before planning starts
    Borrowing borrow = Borrowing{true, true, true, false};
    bool end_outside_bounds = true;
    std::optional<std::int64_t> planning_episode_steps;  // when the time limit is not borrowed
    PlanningGate planning_gate = PlanningGate::always;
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
                                    derive_seed(ctx.seed, "planning")};
    surrogate_ = std::make_unique<SurrogateEnvironment>(world_, planning, ctx.physics, o);
  }

  at::Tensor step(const StepResult& result) override {
    if (!result.state.defined()) throw std::invalid_argument("Dyna needs the generalised states of the environment it acts in");
    if (has_pending_) record(result);
    at::Tensor action = model_free_->step(result);
    pending_x_ = result.state.clone();
    pending_u_ = physical_input(spec_, action).to(at::kDouble).reshape({action.size(0), -1});
    has_pending_ = true;
    return action;
  }

  at::Tensor act(const at::Tensor& observation, bool deterministic) override { return model_free_->act(observation, deterministic); }
  bool ready() const override { return steps_ >= config_.rollout_steps; }

  void begin_episodes() override {
    has_pending_ = false;
    model_free_->begin_episodes();
  }
  TensorMap episode_state() const override {
    TensorMap s;
    for (const auto& [k, v] : model_free_->episode_state()) s["model_free_agent." + k] = v;
    if (has_pending_) {
      s["pending.x"] = pending_x_;
      s["pending.u"] = pending_u_;
    }
    return s;
  }
  void restore_episode(const TensorMap& s) override {
    TensorMap inner;
    for (const auto& [k, v] : s)
      if (k.rfind("model_free_agent.", 0) == 0) inner[k.substr(17)] = v;
    model_free_->restore_episode(inner);
    has_pending_ = s.count("pending.x") != 0;
    if (has_pending_) {
      pending_x_ = s.at("pending.x");
      pending_u_ = s.at("pending.u");
    }
  }
  void discard_rollout() override {
    on_policy_.clear();
    steps_ = 0;
    model_free_->discard_rollout();
  }
  const Actor* actor() const override { return model_free_->actor(); }

  Metrics update(UpdateContext&) override {
    using clock = std::chrono::steady_clock;
    auto seconds = [](clock::time_point since) { return std::chrono::duration<double>(clock::now() - since).count(); };
    Metrics m;
    // D_off = trim(D_off ∪ D_on, capacity)
    if (!on_policy_.empty()) {
      std::vector<at::Tensor> x, u, xn, r, c;
      for (const auto& t : on_policy_) {
        x.push_back(t.x);
        u.push_back(t.u);
        xn.push_back(t.x_next);
        r.push_back(t.reward);
        c.push_back(t.continues);
      }
      const Transitions fresh{at::cat(x), at::cat(u), at::cat(xn), at::cat(r), at::cat(c)};
      if (buffer_.size() > 0) model_trusted_ = measure_model(fresh, m) || config_.planning_gate == PlanningGate::always;
      buffer_.append(fresh);
      on_policy_.clear();
    }
    steps_ = 0;
    auto start = clock::now();
    merge_metrics(m, world_->update(buffer_, model_free_->actor()), "world_model");
    m["time.world_update"] = seconds(start);
    start = clock::now();
    if (config_.allow_update_from_real && model_free_->ready()) {
      UpdateContext real{world_.get(), false};
      merge_metrics(m, model_free_->update(real), "model_free_agent");
    } else {
      model_free_->discard_rollout();
    }
    m["time.real_update"] = seconds(start);
    if (config_.num_planning_steps > 0 && iterations_ >= config_.warmup_iterations && buffer_.size() > 0) {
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
    out[prefix + "counters"] =
        at::tensor({steps_, iterations_, static_cast<std::int64_t>(has_pending_), static_cast<std::int64_t>(model_trusted_)}, at::kLong);
    if (has_pending_) {
      out[prefix + "pending.x"] = pending_x_;
      out[prefix + "pending.u"] = pending_u_;
    }
    for (std::size_t i = 0; i < on_policy_.size(); ++i) {
      const auto p = prefix + "on_policy." + std::to_string(i) + ".";
      out[p + "x"] = on_policy_[i].x;
      out[p + "u"] = on_policy_[i].u;
      out[p + "x_next"] = on_policy_[i].x_next;
      out[p + "reward"] = on_policy_[i].reward;
      out[p + "continues"] = on_policy_[i].continues;
    }
  }

  void load(const TensorMap& in, const std::string& prefix) override {
    world_->load(in, prefix + "world_model.");
    model_free_->load(in, prefix + "model_free_agent.");
    buffer_.load(in, prefix + "buffer.");
    surrogate_->load(in, prefix + "planning_env.");
    auto c = require(in, prefix + "counters");
    steps_ = c[0].item<std::int64_t>();
    iterations_ = c[1].item<std::int64_t>();
    has_pending_ = c[2].item<std::int64_t>() != 0;
    model_trusted_ = c.size(0) < 4 || c[3].item<std::int64_t>() != 0;
    if (has_pending_) {
      pending_x_ = require(in, prefix + "pending.x");
      pending_u_ = require(in, prefix + "pending.u");
    }
    on_policy_.clear();
    for (std::int64_t i = 0; in.count(prefix + "on_policy." + std::to_string(i) + ".x"); ++i) {
      const auto p = prefix + "on_policy." + std::to_string(i) + ".";
      on_policy_.push_back({require(in, p + "x"), require(in, p + "u"), require(in, p + "x_next"), require(in, p + "reward"),
                            require(in, p + "continues")});
    }
  }

 private:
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

  // The transition pending_x --pending_u--> (the state the step reached, before any auto-reset).
  void record(const StepResult& r) {
    const at::Tensor done = r.terminated.logical_or(r.truncated).unsqueeze(1);
    const at::Tensor reached = at::where(done, r.final_state, r.state);
    on_policy_.push_back({pending_x_, pending_u_, reached.clone(), r.reward.to(at::kDouble).clone(),
                          1.0 - r.terminated.to(at::kDouble)});
    ++steps_;
  }

  // Rollouts of the model-free agent in the world model, then its update on them. The real
  // episode in flight is set aside and continued afterwards.
  void plan(Metrics& m) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    const TensorMap real_episode = model_free_->episode_state();
    model_free_->begin_episodes();
    surrogate_->set_start_states(buffer_.all().x);
    StepResult r = surrogate_->reset(derive_seed(ctx_.seed, "planning") + static_cast<std::uint64_t>(iterations_));
    double imagined_return = 0;
    std::int64_t imagined_episodes = 0;
    for (std::int64_t s = 0; s < config_.num_planning_steps; ++s) {
      r = surrogate_->step(model_free_->step(r));
      const auto done = r.terminated.logical_or(r.truncated);
      imagined_episodes += done.sum().item<std::int64_t>();
      imagined_return += at::where(done, r.episode_return, at::zeros_like(r.episode_return)).sum().item<double>();
    }
    model_free_->step(r);  // the reply to the last imagined action completes the rollout
    m["time.planning_rollout"] = std::chrono::duration<double>(clock::now() - start).count();
    const auto update_start = clock::now();
    UpdateContext imagined{world_.get(), true};
    merge_metrics(m, model_free_->update(imagined), "model_free_agent.planning");
    m["time.planning_update"] = std::chrono::duration<double>(clock::now() - update_start).count();
    m["planning.episodes"] = static_cast<double>(imagined_episodes);
    if (imagined_episodes > 0) m["planning.return_mean"] = imagined_return / static_cast<double>(imagined_episodes);
    model_free_->begin_episodes();
    model_free_->restore_episode(real_episode);
  }

  Config config_;
  BuildContext ctx_;
  EnvironmentSpec spec_;
  std::shared_ptr<WorldModel> world_;
  std::unique_ptr<Agent> model_free_;
  std::unique_ptr<SurrogateEnvironment> surrogate_;
  TransitionBuffer buffer_;
  std::vector<Transitions> on_policy_;
  std::int64_t steps_ = 0, iterations_ = 0;
  bool has_pending_ = false;
  bool model_trusted_ = true;  // by the planning gate, after the last measurement
  at::Tensor pending_x_, pending_u_;
};

ATHLETES_REGISTER(Agent, Dyna, "Dyna");

}  // namespace athletes
