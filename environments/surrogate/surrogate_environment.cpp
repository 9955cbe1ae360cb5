#include "environments/surrogate/surrogate_environment.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <stdexcept>
#include <utility>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/state_range.hpp"
#include "athletes/world_model.hpp"

namespace athletes {
namespace {

std::shared_ptr<WorldModel> build_model(const Spec<WorldModel>& spec, BuildContext ctx, const Environment& real) {
  ctx.env = std::make_shared<EnvironmentSpec>(real.spec());
  ctx.physics = physics_of(real);
  return spec.build(ctx);
}

SurrogateEnvironment::Options options_of(const SurrogateEnvironment::Config& c, const BuildContext& ctx) {
  std::optional<double> margin;
  if (c.data_bounds_margin) margin = c.data_bounds_margin->value;
  return {c.borrow, c.end_outside_bounds, c.max_episode_steps, c.precision, ctx.device, ctx.seed, margin, c.guards};
}

std::shared_ptr<Environment> build_real(const Spec<Environment>& spec, BuildContext& ctx) {
  if (spec.empty()) throw std::invalid_argument("a surrogate environment needs `real:`, the environment it imitates");
  BuildContext c = ctx.child("real");
  return spec.build(c);
}

// How each finished episode ended, one reason a row, in one pass over the host flags (a handful of
// tensor ops per imagined step otherwise): a divergence, a termination (the continue head or the
// borrowed rule), a bounds exit, the members' disagreement, else the time limit.
void count_ends(ImaginedEnds& ends, const at::Tensor& diverged, const at::Tensor& terminated, const at::Tensor& out_of_bounds,
                const at::Tensor& uncertain, const at::Tensor& at_limit) {
  const at::Tensor dv = diverged.contiguous(), te = terminated.contiguous(), ob = out_of_bounds.contiguous(),
                   un = uncertain.contiguous(), tl = at_limit.contiguous();
  const bool *d = dv.data_ptr<bool>(), *t = te.data_ptr<bool>(), *o = ob.data_ptr<bool>(), *u = un.data_ptr<bool>(),
             *l = tl.data_ptr<bool>();
  for (std::int64_t i = 0; i < dv.numel(); ++i) {
    if (d[i]) ++ends.diverged;
    else if (t[i]) ++ends.terminated;
    else if (o[i]) ++ends.bounds;
    else if (u[i]) ++ends.uncertain;
    else if (l[i]) ++ends.time_limit;
  }
}

}  // namespace

SurrogateEnvironment::SurrogateEnvironment(const Config& config, BuildContext& ctx)
    : SurrogateEnvironment(nullptr, build_real(config.real, ctx), options_of(config, ctx)) {
  model_ = build_model(config.world_model, ctx.child("world_model"), *real_);
}

SurrogateEnvironment::SurrogateEnvironment(std::shared_ptr<WorldModel> model, std::shared_ptr<Environment> real,
                                           const Options& options)
    : model_(std::move(model)),
      real_(std::move(real)),
      options_(options),
      generator_(at::make_generator<at::CPUGeneratorImpl>(options.seed)) {
  if (!real_) throw std::invalid_argument("a surrogate environment needs the real environment it imitates");
  physics_ = physics_of(*real_);
  spec_ = real_->spec();
  initialise();
}

SurrogateEnvironment::SurrogateEnvironment(std::shared_ptr<WorldModel> model, EnvironmentSpec spec,
                                           std::shared_ptr<const Physics> physics, const Options& options)
    : model_(std::move(model)),
      physics_(std::move(physics)),
      options_(options),
      spec_(std::move(spec)),
      generator_(at::make_generator<at::CPUGeneratorImpl>(options.seed)) {
  if (options_.borrow.reset) throw std::invalid_argument("a surrogate without its real environment cannot borrow the reset");
  initialise();
}

void SurrogateEnvironment::initialise() {
  const bool needs_physics = options_.borrow.reward || options_.borrow.termination ||
                             spec_.layout == ObservationLayout::gymnasium;
  if (needs_physics && !physics_)
    throw std::invalid_argument(spec_.id + " has no differentiable physics to borrow reward, termination or observations from");
  if (!options_.borrow.time_limit) spec_.max_episode_steps = options_.max_episode_steps.value_or(0);
  spec_.id = "Surrogate(" + spec_.id + ")";
  const auto dtype = options_.precision == Precision::float64 ? at::kDouble : at::kFloat;
  const auto opts = at::TensorOptions().dtype(dtype).device(options_.device);
  const std::int64_t B = spec_.num_envs, D = static_cast<std::int64_t>(2 * spec_.coordinates.size());
  x_ = at::zeros({B, D}, opts);
  elapsed_ = at::zeros({B}, at::kLong);
  returns_ = at::zeros({B}, at::kDouble);
  if (!spec_.state_low.empty()) {
    low_ = at::tensor(spec_.state_low, opts);
    high_ = at::tensor(spec_.state_high, opts);
  }
  if (options_.guards.clip_state && !spec_.state_clipped.empty()) {
    std::vector<double> lo(D, -INFINITY), hi(D, INFINITY);
    for (std::int64_t i = 0; i < D; ++i)
      if (spec_.state_clipped[i]) lo[i] = spec_.state_low[i], hi[i] = spec_.state_high[i];
    clip_low_ = at::tensor(lo, opts);
    clip_high_ = at::tensor(hi, opts);
  }
}

void SurrogateEnvironment::set_data_ranges(double reward_low, double reward_high, bool terminations_seen) {
  reward_low_ = reward_low;
  reward_high_ = reward_high;
  terminations_seen_ = terminations_seen;
}

ImaginedEnds SurrogateEnvironment::take_end_counts() { return std::exchange(ends_, ImaginedEnds{}); }

void SurrogateEnvironment::set_max_episode_steps(std::int64_t steps) {
  if (options_.borrow.time_limit) throw std::logic_error(spec_.id + ": the time limit is borrowed from the real environment");
  spec_.max_episode_steps = steps;
}

at::Tensor SurrogateEnvironment::observe(const at::Tensor& x) const {
  at::Tensor obs = spec_.layout == ObservationLayout::gymnasium ? physics_->observe(x) : x;
  return obs.to(at::kCPU, at::kFloat);
}

void SurrogateEnvironment::set_start_states(const at::Tensor& states) {
  start_states_ = states.detach().to(x_.options());
  if (!options_.data_bounds_margin || start_states_.size(0) == 0) return;
  // The data's range per coordinate, widened by margin × extent, within the spec's own bounds.
  const StateRange range = widened_range(start_states_, *options_.data_bounds_margin);
  low_ = range.low.to(x_.options());
  high_ = range.high.to(x_.options());
  if (!spec_.state_low.empty()) {
    low_ = at::maximum(low_, at::tensor(spec_.state_low, x_.options()));
    high_ = at::minimum(high_, at::tensor(spec_.state_high, x_.options()));
  }
}

bool SurrogateEnvironment::start_episodes(const at::Tensor& mask) {
  const at::Tensor m = mask.to(at::kCPU, at::kBool);
  if (!m.any().item<bool>()) return false;
  at::Tensor fresh;
  if (options_.borrow.reset) {
    real_->reset_where(m);
    fresh = physical(*real_).state().to(x_.options());
  } else {
    if (!start_states_.defined() || start_states_.size(0) == 0)
      throw std::logic_error(spec_.id + ": no start states (call set_start_states, or borrow the reset)");
    auto rows = at::randint(start_states_.size(0), {x_.size(0)}, generator_, at::kLong).to(start_states_.device());
    fresh = start_states_.index_select(0, rows);
  }
  auto dm = m.to(x_.device()).unsqueeze(1);
  x_ = at::where(dm, fresh, x_);
  elapsed_.masked_fill_(m, 0);
  returns_.masked_fill_(m, 0.0);
  return true;
}

StepResult SurrogateEnvironment::result(const at::Tensor& final_obs, const at::Tensor& reward, const at::Tensor& terminated,
                                        const at::Tensor& truncated, const at::Tensor& ep_return,
                                        const at::Tensor& ep_length, const at::Tensor& final_state, bool unchanged) const {
  StepResult r;
  r.observation = unchanged ? final_obs : observe(x_);
  r.final_observation = final_obs;
  r.reward = reward;
  r.terminated = terminated;
  r.truncated = truncated;
  r.episode_return = ep_return;
  r.episode_length = ep_length;
  r.state = unchanged && final_state.defined() ? final_state : x_.to(at::kCPU, at::kDouble);
  r.final_state = final_state.defined() ? final_state : r.state;
  return r;
}

StepResult SurrogateEnvironment::reset(std::optional<std::uint64_t> seed) {
  const std::int64_t B = x_.size(0);
  at::Tensor all = at::ones({B}, at::kBool);
  if (options_.borrow.reset) {
    real_->reset(seed);
    x_ = physical(*real_).state().to(x_.options());
    elapsed_.zero_();
    returns_.zero_();
  } else {
    if (seed) generator_.set_current_seed(*seed);
    start_episodes(all);
  }
  auto zeros = at::zeros({B}, at::kDouble);
  auto no = at::zeros({B}, at::kBool);
  return result(observe(x_), zeros, no, no, zeros, at::zeros({B}, at::kLong));
}

StepResult SurrogateEnvironment::reset_where(const at::Tensor& mask) {
  const std::int64_t B = x_.size(0);
  start_episodes(mask);
  auto zeros = at::zeros({B}, at::kDouble);
  auto no = at::zeros({B}, at::kBool);
  return result(observe(x_), zeros, no, no, zeros, at::zeros({B}, at::kLong));
}

StepResult SurrogateEnvironment::step(const at::Tensor& action) {
  at::NoGradGuard no_grad;
  const at::Tensor u = physical_input(spec_, action.to(x_.device())).to(x_.scalar_type());
  const Prediction predicted = model_->predict(x_, u, actor_);
  at::Tensor x_next = predicted.next.detach().to(x_.scalar_type());
  const ImaginedEpisodeGuards& guards = options_.guards;
  at::Tensor uncertain = at::zeros({x_next.size(0)}, at::kBool);
  at::Tensor spread;  // [B] float64 on the host, where the model has members
  if (predicted.disagreement.defined()) {
    spread = predicted.disagreement.detach().to(at::kCPU, at::kDouble).nan_to_num(INFINITY);
    ends_.disagreement_sum += spread.clamp_max(1e30).sum().item<double>();
    ends_.disagreement_count += spread.size(0);
    if (guards.max_disagreement) uncertain = spread > guards.max_disagreement->value;
  }
  // A diverged model (non-finite state) ends the episode from the last finite state with no
  // reward: as a termination, or as a truncation with the guard. Leaving the state bounds
  // truncates it (the critic bootstraps, so an imagined episode's end is neither a reward nor a
  // punishment: Pendulum's rewards are all negative, and ending there as a termination taught
  // the agent to spin out of bounds).
  const at::Tensor diverged = x_next.isfinite().logical_not().any(1);
  const bool any_diverged = options_.end_outside_bounds && diverged.any().item<bool>();
  if (any_diverged) x_next = at::where(diverged.unsqueeze(1), x_, x_next);
  if (clip_low_.defined()) x_next = at::maximum(at::minimum(x_next, clip_high_), clip_low_);
  at::Tensor reward = (options_.borrow.reward ? physics_->reward(x_, u, x_next) : model_->reward(x_, u, x_next))
                          .to(at::kCPU, at::kDouble);
  if (!options_.borrow.reward) {
    ends_.rewards_outside_data += reward.lt(reward_low_).logical_or(reward.gt(reward_high_)).sum().item<std::int64_t>();
    if (guards.bound_reward) reward = reward.clamp(reward_low_, reward_high_);
  }
  if (spread.defined() && guards.disagreement_penalty > 0)
    reward = reward - guards.disagreement_penalty.value * spread.clamp_max(1e30);
  at::Tensor terminated = options_.borrow.termination ? physics_->terminated(x_next) : model_->continues(x_next) < 0.5;
  terminated = terminated.to(at::kCPU);
  if (guards.continue_needs_terminations && !options_.borrow.termination && !terminations_seen_)
    terminated = at::zeros_like(terminated);
  at::Tensor outside = at::zeros({x_next.size(0)}, at::kBool);
  at::Tensor d = at::zeros({x_next.size(0)}, at::kBool);
  if (options_.end_outside_bounds) {
    if (low_.defined()) outside = (x_next < low_).any(1).logical_or((x_next > high_).any(1)).to(at::kCPU);
    if (any_diverged) {
      d = diverged.to(at::kCPU);
      if (guards.divergence_truncates) {
        terminated = terminated.logical_and(d.logical_not());
        outside = outside.logical_or(d);
      } else {
        terminated = terminated.logical_or(d);
      }
      reward = reward.masked_fill(d, 0.0);
    }
  }
  elapsed_ += 1;
  returns_ += reward;
  const std::int64_t limit = spec_.max_episode_steps;
  const at::Tensor at_limit = limit > 0 ? elapsed_ >= limit : at::zeros_like(terminated);
  const at::Tensor out_of_bounds = outside.logical_and(terminated.logical_not());
  const at::Tensor unsure = uncertain.logical_and(terminated.logical_not()).logical_and(out_of_bounds.logical_not());
  const std::int64_t exits_before = ends_.bounds;
  count_ends(ends_, d, terminated, out_of_bounds, unsure, at_limit);
  // A state's bounds exit (count_ends' `bounds`: not a divergence) truncates, the critic
  // bootstrapping there, or with the guard terminates; a divergence that `divergence_truncates`
  // made a truncation stays one. Most steps have no exit: nothing more to compute then.
  at::Tensor out_truncated = out_of_bounds;
  if (ends_.bounds > exits_before) {
    const at::Tensor state_exits = out_of_bounds.logical_and(d.logical_not());
    count_bounds_exits(x_next, state_exits);
    if (guards.bounds_terminate) {
      terminated = terminated.logical_or(state_exits);
      out_truncated = out_of_bounds.logical_and(d);
    }
  }
  at::Tensor truncated = at_limit.logical_or(out_truncated).logical_or(unsure);
  const at::Tensor done = terminated.logical_or(truncated);
  at::Tensor final_state = x_next;
  if (guards.clip_bootstrap && low_.defined() && out_truncated.any().item<bool>()) {
    const at::Tensor clipped = at::maximum(at::minimum(x_next, high_), low_);
    final_state = at::where(out_truncated.to(x_next.device()).unsqueeze(1), clipped, x_next);
  }
  const at::Tensor final_obs = observe(final_state);
  const at::Tensor ep_return = at::where(done, returns_, at::zeros_like(returns_));
  const at::Tensor ep_length = at::where(done, elapsed_, at::zeros_like(elapsed_));
  x_ = x_next;
  const bool restarted = start_episodes(done);  // mostly none: then the final observation is the next one
  return result(final_obs, reward, terminated, truncated, ep_return, ep_length, final_state.to(at::kCPU, at::kDouble), !restarted);
}

void SurrogateEnvironment::count_bounds_exits(const at::Tensor& x_next, const at::Tensor& exited) {
  const std::int64_t entries = x_next.size(1);
  ends_.bounds_through.resize(static_cast<std::size_t>(entries), 0);
  const at::Tensor rows = exited.nonzero().squeeze(1).to(x_next.device());
  const at::Tensor through = furthest_outside(x_next.index_select(0, rows), low_, high_).to(at::kCPU);
  const std::int64_t* e = through.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < through.numel(); ++i) ++ends_.bounds_through[static_cast<std::size_t>(e[i])];
}

at::Tensor SurrogateEnvironment::state() const { return x_.to(at::kCPU, at::kDouble); }

StepResult SurrogateEnvironment::set_state(const at::Tensor& state) {
  if (state.sizes() != x_.sizes()) throw std::invalid_argument(spec_.id + ": state of the wrong shape " + c10::str(state.sizes()));
  x_ = state.detach().to(x_.options());
  const std::int64_t B = x_.size(0);
  auto zeros = at::zeros({B}, at::kDouble);
  auto no = at::zeros({B}, at::kBool);
  return result(observe(x_), zeros, no, no, zeros, at::zeros({B}, at::kLong));
}

EpisodeProgress SurrogateEnvironment::progress() const { return {elapsed_.clone(), returns_.clone()}; }

void SurrogateEnvironment::set_progress(const EpisodeProgress& p) {
  elapsed_.copy_(p.elapsed_steps);
  returns_.copy_(p.episode_return);
}

RenderInfo SurrogateEnvironment::render_info() const {
  if (!real_) throw std::invalid_argument("a surrogate made without its real environment cannot be drawn");
  return renderable(*real_).render_info();
}

std::unique_ptr<StateRenderer> SurrogateEnvironment::make_renderer(RenderSize size) const {
  if (!real_) throw std::invalid_argument("a surrogate made without its real environment cannot be drawn");
  return renderable(*real_).make_renderer(size);
}

void SurrogateEnvironment::save(TensorMap& out, const std::string& prefix) const {
  out[prefix + "x"] = x_.cpu();
  out[prefix + "elapsed_steps"] = elapsed_;
  out[prefix + "episode_return"] = returns_;
  out[prefix + "generator"] = generator_.get_state();
  if (start_states_.defined()) out[prefix + "start_states"] = start_states_.cpu();
  if (real_) real_->save(out, prefix + "real.");
  model_->save(out, prefix + "world_model.");
}

void SurrogateEnvironment::load(const TensorMap& in, const std::string& prefix) {
  x_ = require(in, prefix + "x").to(x_.options());
  elapsed_.copy_(require(in, prefix + "elapsed_steps"));
  returns_.copy_(require(in, prefix + "episode_return"));
  generator_.set_state(require(in, prefix + "generator"));
  if (auto it = in.find(prefix + "start_states"); it != in.end()) start_states_ = it->second.to(x_.options());
  if (real_) real_->load(in, prefix + "real.");
  model_->load(in, prefix + "world_model.");
}

ATHLETES_REGISTER(Environment, SurrogateEnvironment, "Surrogate");

}  // namespace athletes
