#include "environments/surrogate/surrogate_environment.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <stdexcept>

#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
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
  return {c.borrow, c.end_outside_bounds, c.max_episode_steps, c.precision, ctx.device, ctx.seed, margin};
}

std::shared_ptr<Environment> build_real(const Spec<Environment>& spec, BuildContext& ctx) {
  if (spec.empty()) throw std::invalid_argument("a surrogate environment needs `real:`, the environment it imitates");
  BuildContext c = ctx.child("real");
  return spec.build(c);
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
}

at::Tensor SurrogateEnvironment::observe(const at::Tensor& x) const {
  at::Tensor obs = spec_.layout == ObservationLayout::gymnasium ? physics_->observe(x) : x;
  return obs.to(at::kCPU, at::kFloat);
}

void SurrogateEnvironment::set_start_states(const at::Tensor& states) {
  start_states_ = states.detach().to(x_.options());
  if (!options_.data_bounds_margin || start_states_.size(0) == 0) return;
  // The data's range per coordinate, widened by margin × extent (an extent of 0 still leaves a
  // band of margin × 1e-3), within the spec's own bounds.
  const at::Tensor lo = std::get<0>(start_states_.min(0)), hi = std::get<0>(start_states_.max(0));
  const at::Tensor width = (hi - lo).clamp_min(1e-3) * *options_.data_bounds_margin;
  low_ = lo - width;
  high_ = hi + width;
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
  at::Tensor x_next = model_->dynamics(x_, u, actor_).detach().to(x_.scalar_type());
  // A diverged model (non-finite state) ends the episode as a termination from the last finite
  // state with no reward; leaving the state bounds truncates it (the critic bootstraps, so an
  // imagined episode's end is neither a reward nor a punishment: Pendulum's rewards are all
  // negative, and ending there as a termination taught the agent to spin out of bounds).
  const at::Tensor diverged = x_next.isfinite().logical_not().any(1);
  const bool any_diverged = options_.end_outside_bounds && diverged.any().item<bool>();
  if (any_diverged) x_next = at::where(diverged.unsqueeze(1), x_, x_next);
  at::Tensor reward = (options_.borrow.reward ? physics_->reward(x_, u, x_next) : model_->reward(x_, u, x_next))
                          .to(at::kCPU, at::kDouble);
  at::Tensor terminated = options_.borrow.termination ? physics_->terminated(x_next) : model_->continues(x_next) < 0.5;
  at::Tensor outside = at::zeros({x_next.size(0)}, at::kBool);
  if (options_.end_outside_bounds) {
    if (low_.defined()) outside = (x_next < low_).any(1).logical_or((x_next > high_).any(1)).to(at::kCPU);
    if (any_diverged) {
      const at::Tensor d = diverged.to(at::kCPU);
      terminated = terminated.to(at::kCPU).logical_or(d);
      reward = reward.masked_fill(d, 0.0);
    }
  }
  terminated = terminated.to(at::kCPU);
  elapsed_ += 1;
  returns_ += reward;
  const std::int64_t limit = spec_.max_episode_steps;
  at::Tensor truncated = limit > 0 ? elapsed_ >= limit : at::zeros_like(terminated);
  truncated = truncated.logical_or(outside.logical_and(terminated.logical_not()));
  const at::Tensor done = terminated.logical_or(truncated);
  const at::Tensor final_obs = observe(x_next);
  const at::Tensor ep_return = at::where(done, returns_, at::zeros_like(returns_));
  const at::Tensor ep_length = at::where(done, elapsed_, at::zeros_like(elapsed_));
  x_ = x_next;
  const bool restarted = start_episodes(done);  // mostly none: then the final observation is the next one
  return result(final_obs, reward, terminated, truncated, ep_return, ep_length, x_next.to(at::kCPU, at::kDouble), !restarted);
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
