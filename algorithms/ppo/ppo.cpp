// PPO (thesis §2.2.1): act with the stochastic policy, then learn from the collector's rollout —
// targets by Alg. 8 (or GAE) and Alg. 9, then each configured updater in turn (Alg. 2's
// proximal step, optionally Alg. 4's dreaming).
#include "algorithms/ppo/ppo.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/ppo/targets.hpp"
#include "athletes/nn/module_state.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"

namespace athletes {

ATHLETES_DEFINE_KIND(ActorCriticUpdater);

PPO::PPO(const Config& config, BuildContext& ctx)
    : config_(config), ctx_(ctx), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {
  if (!ctx.env) throw std::invalid_argument("PPO needs the environment's spaces (build it with an environment)");
  nets_ = std::make_unique<ActorCritic>(config, *ctx.env, ctx.device, ctx.physics);
  actor_ = std::make_unique<PolicyActor>(*nets_);
  for (std::size_t i = 0; i < config.updaters.size(); ++i) {
    BuildContext c = ctx.child("updaters." + std::to_string(i));
    updaters_.push_back(config.updaters[i].build(c));
  }
}

PPO::~PPO() = default;

const Actor* PPO::actor() const { return actor_.get(); }

bool PPO::on_host(const at::Tensor& observation) const {
  return nets_->host && observation.is_cpu() && observation.scalar_type() == at::kFloat;
}

Decision PPO::act(const ActInput& given) {
  ActInput input = given;
  if (!input.previous_action.defined())  // an agent driven without a rollout: no previous action
    input.previous_action = torch::zeros({input.observation.size(0), nets_->action_dim}, torch::TensorOptions().dtype(at::kFloat));
  if (on_host(input.observation)) return act_on_host(input);
  torch::NoGradGuard no_grad;
  auto& n = *nets_;
  const auto obs = input.observation.to(ctx_.device);
  const auto dist = n.policy(obs);
  Decision d;
  d.sample = dist.sample(generator_);
  d.log_prob = dist.log_prob(d.sample);
  d.value = n.value(obs, input.previous_action.to(ctx_.device));
  d.action = n.to_environment(d.sample);
  return d;
}

at::Tensor PPO::act_deterministic(const at::Tensor& observation) {
  if (on_host(observation)) return act_deterministic_on_host(observation);
  torch::NoGradGuard no_grad;
  return nets_->to_environment(nets_->policy(observation.to(ctx_.device)).mode());
}

// act() with the policy and critic evaluated by HostNetworks: the same random draws as the
// autograd path (one at::rand / at::randn per step).
Decision PPO::act_on_host(const ActInput& input) {
  auto& n = *nets_;
  auto& host = *n.host;
  const auto obs = input.observation.contiguous();
  const at::Tensor& given = input.previous_action;
  const auto previous = given.is_cpu() && given.scalar_type() == at::kFloat ? given.contiguous() : given.to(at::kCPU, at::kFloat).contiguous();
  const std::int64_t B = obs.size(0), A = n.action_dim;
  const auto f32 = torch::TensorOptions().dtype(at::kFloat);
  const float* out = host.policy(obs.data_ptr<float>(), B);
  Decision d;
  d.log_prob = torch::empty({B}, f32);
  if (n.discrete) {
    const auto uniform = at::rand({B, A}, generator_, f32);
    d.sample = torch::empty({B}, torch::TensorOptions().dtype(at::kLong));
    sample_categorical(out, uniform.data_ptr<float>(), B, A, d.sample.data_ptr<std::int64_t>(), d.log_prob.data_ptr<float>());
  } else {
    const auto normal = at::randn({B, A}, generator_, f32);
    d.sample = torch::empty({B, A}, f32);
    sample_gaussian(out, host.log_std(), normal.data_ptr<float>(), B, A, d.sample.data_ptr<float>(), d.log_prob.data_ptr<float>());
  }
  d.value = torch::empty({B}, f32);
  const float* v = host.value(obs.data_ptr<float>(), previous.data_ptr<float>(), B);
  std::copy(v, v + B, d.value.data_ptr<float>());
  d.action = n.to_environment(d.sample);
  return d;
}

at::Tensor PPO::act_deterministic_on_host(const at::Tensor& observation) {
  auto& n = *nets_;
  const auto obs = observation.contiguous();
  const std::int64_t B = obs.size(0), A = n.action_dim;
  const float* out = n.host->policy(obs.data_ptr<float>(), B);
  if (!n.discrete) return n.to_environment(torch::from_blob(const_cast<float*>(out), {B, A}, torch::kFloat).clone());
  auto action = torch::empty({B}, torch::TensorOptions().dtype(at::kLong));
  std::int64_t* a = action.data_ptr<std::int64_t>();
  for (std::int64_t e = 0; e < B; ++e) a[e] = std::max_element(out + e * A, out + (e + 1) * A) - (out + e * A);
  return action;
}

DensePolicy PPO::dense_policy() const {
  const auto& n = *nets_;
  DensePolicy p;
  p.environment = n.spec.id;
  p.activation = config_.actor_activation;
  p.output = n.discrete ? DensePolicy::Output::argmax : DensePolicy::Output::clipped_mean;
  for (const auto& module : n.actor->net->children()) {
    const auto* linear = module->as<torch::nn::Linear>();
    if (!linear) continue;  // the activations between the layers
    const at::Tensor w = linear->weight.detach().to(at::kCPU, at::kFloat).contiguous();
    const at::Tensor b = linear->bias.detach().to(at::kCPU, at::kFloat).contiguous();
    DenseLayer layer;
    layer.outputs = w.size(0);
    layer.inputs = w.size(1);
    layer.weight.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
    layer.bias.assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
    p.layers.push_back(std::move(layer));
  }
  if (!n.discrete) {
    // As to_environment clips (in float32).
    for (double v : n.spec.action_space.low) p.low.push_back(static_cast<float>(v));
    for (double v : n.spec.action_space.high) p.high.push_back(static_cast<float>(v));
  }
  validate(p);
  return p;
}

double PPO::apply_learning_rate_schedule(double progress) {
  const double floor = config_.lr_min_fraction;
  double factor = 1.0;
  if (config_.cosine_restart_period) {
    // Cosine annealing with warm restarts, per update.
    double period = static_cast<double>(*config_.cosine_restart_period), t = static_cast<double>(updates_);
    while (t >= period) {
      t -= period;
      period *= config_.cosine_period_mult;
    }
    factor = floor + (1 - floor) * 0.5 * (1 + std::cos(M_PI * t / period));
  } else if (config_.lr_schedule == LearningRateSchedule::constant) {
    return 1.0;
  } else {
    const double p = std::clamp(progress, 0.0, 1.0);
    const double left = config_.lr_schedule == LearningRateSchedule::linear ? 1 - p : 0.5 * (1 + std::cos(M_PI * p));
    factor = floor + (1 - floor) * left;
  }
  nets_->actor_optimizer->set_lr(config_.lr_actor * factor);
  nets_->critic_optimizer->set_lr(config_.lr_critic * factor);
  return factor;
}

namespace {
// The optimizers' learning rates scaled by the update context's trust for one update, restored
// however the update ends.
class ScaledLearningRates {
 public:
  ScaledLearningRates(FlatAdamW& actor, FlatAdamW& critic, double factor)
      : actor_(actor), critic_(critic), actor_lr_(actor.lr()), critic_lr_(critic.lr()) {
    actor.set_lr(actor_lr_ * factor);
    critic.set_lr(critic_lr_ * factor);
  }
  ~ScaledLearningRates() {
    actor_.set_lr(actor_lr_);
    critic_.set_lr(critic_lr_);
  }
  ScaledLearningRates(const ScaledLearningRates&) = delete;
  ScaledLearningRates& operator=(const ScaledLearningRates&) = delete;

 private:
  FlatAdamW &actor_, &critic_;
  double actor_lr_, critic_lr_;
};
}  // namespace

Metrics PPO::update(const Rollout& rollout, UpdateContext& context) {
  if (rollout.size() == 0) return {};
  if (context.trust <= 0.0) return {{"untrusted_skipped", 1.0}};  // data not trusted at all: no step
  auto& n = *nets_;
  const std::int64_t T = rollout.size(), B = rollout.envs();
  // Truncated episodes bootstrap from the last observation before the auto-reset, on the
  // critic that saw the rollout (the one about to be updated).
  auto bootstrap = torch::zeros({T, B}, torch::TensorOptions().dtype(at::kFloat));
  {
    torch::NoGradGuard no_grad;
    const auto term = rollout.terminated.narrow(0, 0, T).to(at::kCPU).contiguous();
    const auto trunc = rollout.truncated.narrow(0, 0, T).to(at::kCPU).contiguous();
    const bool* te = term.data_ptr<bool>();
    const bool* tr = trunc.data_ptr<bool>();
    for (std::int64_t t = 0; t < T; ++t) {
      bool any = false;
      for (std::int64_t e = 0; e < B; ++e) any |= tr[t * B + e] && !te[t * B + e];
      if (!any) continue;
      const at::Tensor final_obs = rollout.next_observations[t];
      const at::Tensor encoded = n.encode_action(rollout.actions[t]);
      if (on_host(final_obs)) {
        const auto o = final_obs.contiguous(), a = encoded.contiguous();
        const float* v = n.host->value(o.data_ptr<float>(), a.data_ptr<float>(), B);
        std::copy(v, v + B, bootstrap.data_ptr<float>() + t * B);
      } else {
        bootstrap[t].copy_(n.value(final_obs.to(ctx_.device), encoded.to(ctx_.device)));
      }
    }
  }
  ReturnScale scale{return_mean_, return_std_};
  const RolloutBatch batch = prepare_batch(rollout, bootstrap, config_, scale, ctx_.device);
  return_mean_ = scale.mean;
  return_std_ = scale.std;
  const double lr_factor = apply_learning_rate_schedule(context.progress);
  const ScaledLearningRates trusted(*n.actor_optimizer, *n.critic_optimizer, context.trust);
  Metrics metrics;
  for (std::size_t i = 0; i < updaters_.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    merge_metrics(metrics, updaters_[i]->update(n, batch, context), updaters_[i]->metrics_prefix());
    // Each updater's share of the update (LBPO's wall-time split: proximal vs dreaming).
    metrics["time." + config_.updaters[i].type()] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  metrics["return_scale"] = return_std_;
  if (config_.cosine_restart_period || config_.lr_schedule != LearningRateSchedule::constant) metrics["lr_factor"] = lr_factor;
  updates_ += 1;
  return metrics;
}

void PPO::save(TensorMap& out, const std::string& prefix) const {
  const auto& n = *nets_;
  save_module(*n.actor, out, prefix + "actor.");
  save_module(*n.critic, out, prefix + "critic.");
  n.actor_optimizer->save(out, prefix + "actor_optimizer.");
  n.critic_optimizer->save(out, prefix + "critic_optimizer.");
  out[prefix + "generator"] = generator_.get_state();
  out[prefix + "updates"] = torch::scalar_tensor(updates_, at::kLong);
  out[prefix + "return_scale.mean"] = torch::scalar_tensor(return_mean_, at::kDouble);
  out[prefix + "return_scale.std"] = torch::scalar_tensor(return_std_, at::kDouble);
  for (std::size_t i = 0; i < updaters_.size(); ++i) updaters_[i]->save(out, prefix + "updaters." + std::to_string(i) + ".");
}

void PPO::load(const TensorMap& in, const std::string& prefix) {
  auto& n = *nets_;
  load_module(*n.actor, in, prefix + "actor.");
  load_module(*n.critic, in, prefix + "critic.");
  n.actor_optimizer->load(in, prefix + "actor_optimizer.");
  n.critic_optimizer->load(in, prefix + "critic_optimizer.");
  generator_.set_state(require(in, prefix + "generator"));
  updates_ = require(in, prefix + "updates").item<std::int64_t>();
  return_mean_ = require(in, prefix + "return_scale.mean").item<double>();
  return_std_ = require(in, prefix + "return_scale.std").item<double>();
  for (std::size_t i = 0; i < updaters_.size(); ++i) updaters_[i]->load(in, prefix + "updaters." + std::to_string(i) + ".");
}

ATHLETES_REGISTER(Agent, PPO, "PPO");

}  // namespace athletes
