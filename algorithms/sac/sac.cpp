// Soft Actor-Critic (Haarnoja et al. 2018, with the automatic temperature of "SAC: Algorithms and
// Applications"), as Stable-Baselines3 runs it:
//
//   every update: store the rollout's transitions in the replay buffer D
//   once |D| ≥ learning_starts, for each of gradient_steps:
//     (o, a, r, o', d) ~ D
//     ã, log π(ã|o) = squashed Gaussian (reparameterised);  α = exp(log α)
//     L_α = −log α · (log π(ã|o) + H̄)                                  (H̄: target entropy, −|A|)
//     y = r + γ (1 − d) (min_i Q̄_i(o', ã') − α log π(ã'|o')),  ã' ~ π(·|o')
//     L_Q = ½ Σ_i (Q_i(o, a) − y)²;   L_π = α log π(ã|o) − min_i Q_i(o, ã)
//     Q̄_i ← τ Q_i + (1 − τ) Q̄_i                                       (every target_update_interval)
//
// Until learning_starts real transitions are stored, actions are uniform in the action box (SB3's
// warm-up). Inside Dyna (MBPO), imagined rollouts (UpdateContext::imagined) go to a model buffer of
// their own and take no gradient steps; each batch then draws `real_ratio` of its rows from the
// real buffer and the rest from the model buffer. Actions are squashed by tanh into [−1, 1] (what D stores and the critics see) and
// scaled to the environment's box. Truncations bootstrap (o' is the observation before the reset);
// terminations do not. Discrete action spaces are refused (SAC-discrete is another algorithm).
// The networks live on the run's device; the replay data in host memory, each batch moved over.
//
// LBPO over SAC (`dreaming:`): every `dreaming_every` gradient steps, the shared dreaming update
// (algorithms/dreaming/) from states of the replay data, through the world model the update
// context carries (Dyna's) or dreaming's own: the actor maximises V(x_h) = min_i Q_i(o(x_h),
// tanh μ(o(x_h))) along h steps of its noisy actions through the model, the model's x_h
// depending on the actor's earlier actions (and, in full mode, on the actor inside its Lagrangian).
#include "algorithms/sac/sac.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>

#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/sac/host_sac_step.hpp"
#include "athletes/environment.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/nn/module_state.hpp"
#include "athletes/optim/flat_adamw.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"

namespace athletes {
namespace {

// One tensor over parameters that lie back to back in one storage (FlatAdamW's views).
at::Tensor flat_span(const std::vector<at::Tensor>& params) {
  std::int64_t total = 0;
  for (const auto& p : params) {
    if (!p.is_contiguous() || p.storage_offset() != params.front().storage_offset() + total || !p.storage().is_alias_of(params.front().storage()))
      throw std::logic_error("SAC: the critics' parameters are not one flat buffer");
    total += p.numel();
  }
  const at::Tensor& first = params.front();
  return at::empty({0}, first.options()).set_(first.storage(), first.storage_offset(), {total}, {1});
}

void copy_parameters(torch::nn::Sequential& from, torch::nn::Sequential& to) {
  torch::NoGradGuard no_grad;
  const auto source = from->parameters(), target = to->parameters();
  for (std::size_t i = 0; i < source.size(); ++i) target[i].copy_(source[i]);
}

}  // namespace

SAC::SAC(const Config& c, BuildContext& ctx) : config_(c), ctx_(ctx), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {
  if (!ctx.env) throw std::invalid_argument("SAC needs the environment's spaces (build it with an environment)");
  const Space& actions = ctx.env->action_space;
  if (actions.is_discrete())
    throw std::invalid_argument("SAC needs a continuous (Box) action space; " + ctx.env->id +
                                " has a discrete one (SAC-discrete is another algorithm: use PPO there)");
  obs_ = ctx.env->observation_space.flat_size();
  act_ = actions.flat_size();
  const auto on_device = torch::TensorOptions().dtype(at::kFloat).device(ctx.device);
  low_ = torch::tensor(actions.low, torch::TensorOptions().dtype(at::kFloat)).to(ctx.device);
  high_ = torch::tensor(actions.high, torch::TensorOptions().dtype(at::kFloat)).to(ctx.device);
  actor_ = make_mlp(obs_, c.actor_hidden, 2 * act_, c.activation);
  actor_->to(ctx.device);
  for (auto* q : {&q1_, &q2_, &q1_target_, &q2_target_}) {
    *q = make_mlp(obs_ + act_, c.critic_hidden, 1, c.activation);
    (*q)->to(ctx.device);
  }
  copy_parameters(q1_, q1_target_);
  copy_parameters(q2_, q2_target_);
  for (auto& p : q1_target_->parameters()) p.set_requires_grad(false);
  for (auto& p : q2_target_->parameters()) p.set_requires_grad(false);
  log_alpha_ = torch::full({1}, std::log(std::max(c.initial_alpha.value, 1e-30)), on_device).set_requires_grad(true);
  actor_optimizer_ = std::make_unique<FlatAdamW>(actor_->parameters(), c.lr, 0.0);
  std::vector<at::Tensor> critics = q1_->parameters(), targets = q1_target_->parameters();
  for (auto& p : q2_->parameters()) critics.push_back(p);
  for (auto& p : q2_target_->parameters()) targets.push_back(p);
  critic_optimizer_ = std::make_unique<FlatAdamW>(critics, c.lr, 0.0);
  // The critics are views into the optimizer's flat buffer, in this order; the targets become
  // views into one buffer of their own in the same order, so that the Polyak step is two
  // tensor ops instead of two per parameter tensor (a third of a small network's step).
  critics_flat_ = flat_span(critics);
  targets_flat_ = torch::cat([&] {
    std::vector<at::Tensor> flat;
    for (auto& p : targets) flat.push_back(p.detach().reshape({-1}));
    return flat;
  }());
  std::int64_t at = 0;
  for (auto& p : targets) {
    p.set_data(targets_flat_.narrow(0, at, p.numel()).view(p.sizes()));
    at += p.numel();
  }
  alpha_optimizer_ = std::make_unique<FlatAdamW>(std::vector<at::Tensor>{log_alpha_}, c.lr, 0.0);
  target_entropy_ = c.target_entropy.value_or(-static_cast<double>(act_));
  // Dreaming starts from generalised states: the buffers keep them.
  const std::int64_t states = c.dreaming ? 2 * static_cast<std::int64_t>(ctx.env->coordinates.size()) : 0;
  if (c.dreaming && states == 0) throw std::invalid_argument("SAC's `dreaming` needs a physical environment (generalised states); " + ctx.env->id + " has none");
  buffer_ = std::make_unique<ReplayBuffer>(c.buffer_size, obs_, act_, states);
  if (c.real_ratio < 1.0) model_buffer_ = std::make_unique<ReplayBuffer>(c.model_buffer_size, obs_, act_, states);
  if (c.dreaming) {
    BuildContext child = ctx.child("dreaming");
    dreamer_ = std::make_unique<Dreamer>(*c.dreaming, child);
  }
  actor_at_state_ = std::make_unique<SquashedMeanActor>([this](const at::Tensor& x) { return mean_action_at_state(x); });
  if (c.host_kernels && ctx.device.is_cpu() && HostSacStep::supported(*actor_optimizer_, *critic_optimizer_, *alpha_optimizer_))
    host_step_ = std::make_unique<HostSacStep>(HostSacStep::Shape{obs_, act_, c.actor_hidden, c.critic_hidden, c.activation},
                                               *actor_optimizer_, *critic_optimizer_, *alpha_optimizer_, targets_flat_.data_ptr<float>());
}


SAC::~SAC() = default;

Decision SAC::act(const ActInput& input) {
  torch::NoGradGuard no_grad;
  const std::int64_t B = input.observation.size(0);
  Decision d;
  if (real_steps_ < config_.learning_starts) {  // warm-up: uniform in [−1, 1], as SB3 samples the box
    d.sample = (torch::rand({B, act_}, generator_, torch::TensorOptions().dtype(at::kFloat)) * 2 - 1).to(ctx_.device);
  } else {
    d.sample = squashed(input.observation.to(ctx_.device, at::kFloat), /*deterministic=*/false).first;
  }
  d.action = to_box(d.sample);
  return d;
}

at::Tensor SAC::act_deterministic(const at::Tensor& observation) {
  torch::NoGradGuard no_grad;
  return to_box(squashed(observation.to(ctx_.device, at::kFloat), /*deterministic=*/true).first);
}

Metrics SAC::update(const Rollout& rollout, UpdateContext& context) {
  if (context.imagined) {
    if (!model_buffer_) throw std::invalid_argument("SAC was handed imagined transitions: give it `real_ratio` below 1 to learn from them (MBPO)");
    model_buffer_->append(rollout);
    return {{"model_buffer_size", static_cast<double>(model_buffer_->size())}};
  }
  buffer_->append(rollout);
  real_steps_ += rollout.size() * rollout.envs();
  if (real_steps_ < config_.learning_starts) return {{"buffer_size", static_cast<double>(buffer_->size())}};
  const std::int64_t steps = config_.gradient_steps < 0 ? rollout.size() * rollout.envs() : config_.gradient_steps.value;
  const std::int64_t dreams_before = gradient_steps_ / config_.dreaming_every;
  double actor_loss = 0, critic_loss = 0, alpha_loss = 0, entropy = 0;
  for (std::int64_t i = 0; i < steps; ++i) {
    throw_if_interrupted();
    const Losses l = gradient_step(on_device(batch()));
    actor_loss += l.actor;
    critic_loss += l.critic;
    alpha_loss += l.alpha;
    entropy += l.entropy;
  }
  const double n = std::max<double>(1.0, static_cast<double>(steps));
  Metrics m{{"actor_loss", actor_loss / n},   {"critic_loss", critic_loss / n},
            {"alpha_loss", alpha_loss / n},   {"entropy", entropy / n},
            {"alpha", alpha()},               {"gradient_steps", static_cast<double>(steps)},
            {"buffer_size", static_cast<double>(buffer_->size())}};
  if (dreamer_ && gradient_steps_ / config_.dreaming_every > dreams_before) merge_metrics(m, dream(context), dreamer_->config().metrics_prefix);
  return m;
}

void SAC::save(TensorMap& out, const std::string& prefix) const {
  save_module(*actor_, out, prefix + "actor.");
  save_module(*q1_, out, prefix + "q1.");
  save_module(*q2_, out, prefix + "q2.");
  save_module(*q1_target_, out, prefix + "q1_target.");
  save_module(*q2_target_, out, prefix + "q2_target.");
  out[prefix + "log_alpha"] = log_alpha_.detach().clone();
  actor_optimizer_->save(out, prefix + "actor_optimizer.");
  critic_optimizer_->save(out, prefix + "critic_optimizer.");
  alpha_optimizer_->save(out, prefix + "alpha_optimizer.");
  buffer_->save(out, prefix + "buffer.");
  if (model_buffer_) model_buffer_->save(out, prefix + "model_buffer.");
  if (dreamer_) dreamer_->save(out, prefix + "dreaming.");
  out[prefix + "generator"] = generator_.get_state();
  out[prefix + "real_steps"] = at::scalar_tensor(real_steps_, at::kLong);
  out[prefix + "gradient_steps"] = at::scalar_tensor(gradient_steps_, at::kLong);
}

void SAC::load(const TensorMap& in, const std::string& prefix) {
  load_module(*actor_, in, prefix + "actor.");
  load_module(*q1_, in, prefix + "q1.");
  load_module(*q2_, in, prefix + "q2.");
  load_module(*q1_target_, in, prefix + "q1_target.");
  load_module(*q2_target_, in, prefix + "q2_target.");
  {
    torch::NoGradGuard no_grad;
    log_alpha_.copy_(require(in, prefix + "log_alpha"));
  }
  actor_optimizer_->load(in, prefix + "actor_optimizer.");
  critic_optimizer_->load(in, prefix + "critic_optimizer.");
  alpha_optimizer_->load(in, prefix + "alpha_optimizer.");
  buffer_->load(in, prefix + "buffer.");
  if (model_buffer_) model_buffer_->load(in, prefix + "model_buffer.");
  if (dreamer_) dreamer_->load(in, prefix + "dreaming.");
  generator_.set_state(require(in, prefix + "generator"));
  real_steps_ = require(in, prefix + "real_steps").item<std::int64_t>();
  gradient_steps_ = require(in, prefix + "gradient_steps").item<std::int64_t>();
}


// tanh(u), u ~ N(μ(o), σ(o)) reparameterised (the mean for deterministic), with log π(a|o)
// corrected for the squashing: Σ log N(u) − Σ log(1 − tanh²u + 1e-6) (SB3's ε).
std::pair<at::Tensor, at::Tensor> SAC::squashed(const at::Tensor& observation, bool deterministic) {
  const ActionDistribution g = gaussian(observation);
  const at::Tensor &mean = g.mean, &log_std = g.log_std;
  if (deterministic) return {mean.tanh(), at::Tensor()};
  // Drawn from the agent's own (host) stream, whatever the device: runs repeat on any device.
  const at::Tensor noise = torch::randn(mean.sizes(), generator_, torch::TensorOptions().dtype(at::kFloat)).to(mean.device());
  const at::Tensor u = mean + log_std.exp() * noise;
  const at::Tensor a = u.tanh();
  const at::Tensor gaussian = (-0.5 * noise.pow(2) - log_std - 0.5 * std::log(2 * M_PI)).sum(1);
  return {a, gaussian - (1 - a.pow(2) + 1e-6).log().sum(1)};
}

// A minibatch: all real, or real_ratio of it real and the rest imagined once there are imagined rows.
ReplayBatch SAC::batch(std::int64_t n, bool imagined_too) {
  if (!imagined_too || !model_buffer_ || model_buffer_->size() == 0) return buffer_->sample(n, generator_);
  const auto real = static_cast<std::int64_t>(std::llround(config_.real_ratio.value * static_cast<double>(n)));
  if (real == 0) return model_buffer_->sample(n, generator_);
  if (real >= n) return buffer_->sample(n, generator_);
  const ReplayBatch a = buffer_->sample(real, generator_), b = model_buffer_->sample(n - real, generator_);
  return {at::cat({a.observations, b.observations}), at::cat({a.actions, b.actions}), at::cat({a.rewards, b.rewards}),
          at::cat({a.next_observations, b.next_observations}), at::cat({a.terminated, b.terminated}),
          a.states.defined() ? at::cat({a.states, b.states}) : at::Tensor()};
}

ReplayBatch SAC::on_device(const ReplayBatch& b) const {
  const auto d = ctx_.device;
  return {b.observations.to(d), b.actions.to(d), b.rewards.to(d), b.next_observations.to(d), b.terminated.to(d),
          /*states: the gradient step does not read them*/ at::Tensor()};
}

at::Tensor SAC::forward(torch::nn::Sequential net, const at::Tensor& x) const {  // a holder: shares the module
  return config_.host_kernels ? host_or_module(net, x, config_.activation) : net->forward(x);
}
at::Tensor SAC::q(const torch::nn::Sequential& net, const at::Tensor& o, const at::Tensor& a) const {
  return forward(net, at::cat({o, a}, 1)).squeeze(1);
}

double SAC::alpha() const { return std::exp(log_alpha_.item<double>()); }

ActionDistribution SAC::gaussian(const at::Tensor& observation) const {
  const at::Tensor out = forward(actor_, observation);
  ActionDistribution d;
  d.mean = out.narrow(1, 0, act_);
  d.log_std = out.narrow(1, act_, act_).clamp(-20.0, 2.0);
  return d;
}

SAC::Losses SAC::gradient_step(const ReplayBatch& b) {
  const Losses l = host_step_ ? host_step(b) : autograd_step(b);
  if (++gradient_steps_ % config_.target_update_interval == 0) {
    torch::NoGradGuard no_grad;
    targets_flat_.mul_(1 - config_.tau.value).add_(critics_flat_, config_.tau.value);
  }
  return l;
}

// The same step on host memory: the reparameterisation's draws from the agent's stream in
// autograd_step's order (at o, then at o').
SAC::Losses SAC::host_step(const ReplayBatch& b) {
  const std::int64_t rows = b.observations.size(0);
  const auto f32 = torch::TensorOptions().dtype(at::kFloat);
  const at::Tensor noise = torch::randn({rows, act_}, generator_, f32), next_noise = torch::randn({rows, act_}, generator_, f32);
  const at::Tensor o = b.observations.contiguous(), a = b.actions.contiguous(), r = b.rewards.contiguous(),
                   o2 = b.next_observations.contiguous(), d = b.terminated.contiguous();
  const HostSacStep::Batch batch{rows, o.data_ptr<float>(), a.data_ptr<float>(), r.data_ptr<float>(), o2.data_ptr<float>(),
                                 d.data_ptr<float>(), noise.data_ptr<float>(), next_noise.data_ptr<float>()};
  const HostSacStep::Losses h = host_step_->step(batch, {config_.gamma.value, target_entropy_, config_.learn_alpha});
  return {h.actor, h.critic, h.alpha, h.entropy};
}

SAC::Losses SAC::autograd_step(const ReplayBatch& b) {
  Losses l{};
  // The temperature first, at the policy's current entropy (SB3's order).
  auto [action, log_prob] = squashed(b.observations, false);
  at::Tensor alpha_now = log_alpha_.detach().exp();
  if (config_.learn_alpha) {
    const at::Tensor alpha_loss = -(log_alpha_ * (log_prob.detach() + target_entropy_)).mean();
    alpha_optimizer_->zero_grad();
    alpha_loss.backward();
    alpha_optimizer_->step();
    l.alpha = alpha_loss.item<double>();
  }
  l.entropy = -log_prob.mean().item<double>();
  // The critics' target from the target networks at o' and a fresh action there.
  at::Tensor target;
  {
    torch::NoGradGuard no_grad;
    auto [next_action, next_log_prob] = squashed(b.next_observations, false);
    const at::Tensor next_q = at::minimum(q(q1_target_, b.next_observations, next_action), q(q2_target_, b.next_observations, next_action));
    target = b.rewards + config_.gamma.value * (1 - b.terminated) * (next_q - alpha_now * next_log_prob);
  }
  const at::Tensor critic_loss = 0.5 * (torch::mse_loss(q(q1_, b.observations, b.actions), target) +
                                        torch::mse_loss(q(q2_, b.observations, b.actions), target));
  critic_optimizer_->zero_grad();
  critic_loss.backward();
  critic_optimizer_->step();
  l.critic = critic_loss.item<double>();
  // The actor against the updated critics (their gradients are cleared before their next step).
  const at::Tensor q_pi = at::minimum(q(q1_, b.observations, action), q(q2_, b.observations, action));
  const at::Tensor actor_loss = (alpha_now * log_prob - q_pi).mean();
  actor_optimizer_->zero_grad();
  actor_loss.backward();
  actor_optimizer_->step();
  l.actor = actor_loss.item<double>();
  return l;
}

// The observation o(x) of generalised states x, on the networks' device.
at::Tensor SAC::observe(const at::Tensor& x) const {
  if (ctx_.env->layout == ObservationLayout::generalized) return x.to(ctx_.device, at::kFloat);
  if (!ctx_.physics) throw std::logic_error(ctx_.env->id + ": no physics to observe imagined states with");
  return ctx_.physics->observe(x).to(ctx_.device, at::kFloat);
}

// tanh(μ(o(x))) in the box, o(x) the observation of the generalised state x.
at::Tensor SAC::mean_action_at_state(const at::Tensor& x) const {
  torch::nn::Sequential actor = actor_;  // a holder of the same module (forward is not const)
  return to_box(actor->forward(observe(x)).narrow(1, 0, act_).tanh());
}

ATHLETES_REGISTER(Agent, SAC, "SAC");

}  // namespace athletes
