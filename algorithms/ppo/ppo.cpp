#include "algorithms/ppo/ppo.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "algorithms/ppo/ppo_networks.hpp"
#include "algorithms/ppo/returns.hpp"
#include "athletes/config/error.hpp"
#include "athletes/environment.hpp"
#include "athletes/physics.hpp"
#include "athletes/registry.hpp"
#include "athletes/world_model.hpp"
#include "athletes/updater.hpp"

namespace athletes {

// ---- config types ---------------------------------------------------------------------------------

BatchSize BatchSize::from_node(const config::Node& n, const std::string& path) {
  if (n.is_scalar() && n.text() == "all") return {0};
  std::int64_t v = config::decode_int(n, path, 1, std::numeric_limits<std::int64_t>::max(), "int64");
  return {v};
}

config::Node BatchSize::to_node() const {
  return config::Node::scalar(value == 0 ? "all" : std::to_string(value));
}

// ---- networks and distributions --------------------------------------------------------------------

torch::nn::Sequential make_mlp(std::int64_t in, const std::vector<std::int64_t>& hidden, std::int64_t out,
                               Activation activation) {
  torch::nn::Sequential net;
  std::int64_t width = in;
  for (auto h : hidden) {
    net->push_back(torch::nn::Linear(width, h));
    switch (activation) {
      case Activation::tanh: net->push_back(torch::nn::Tanh()); break;
      case Activation::relu: net->push_back(torch::nn::ReLU()); break;
      case Activation::leaky_relu: net->push_back(torch::nn::LeakyReLU()); break;
      case Activation::softplus: net->push_back(torch::nn::Softplus()); break;
      case Activation::elu: net->push_back(torch::nn::ELU()); break;
    }
    width = h;
  }
  net->push_back(torch::nn::Linear(width, out));
  return net;
}

at::Tensor ActionDistribution::sample(at::Generator& gen) const {
  torch::NoGradGuard no_grad;
  if (discrete) {
    // Gumbel-max: argmax(logits + G) is a Categorical sample.
    auto u = at::rand(logits.sizes(), gen, logits.options().device(at::kCPU)).to(logits.device()).clamp(1e-20, 1.0);
    return (logits - (-u.log()).log()).argmax(1);
  }
  // Noise from the agent's CPU generator, moved to the policy's device (CUDA works the same way).
  return mean + log_std.exp() * at::randn(mean.sizes(), gen, mean.options().device(at::kCPU)).to(mean.device());
}

at::Tensor ActionDistribution::rsample(const at::Tensor& noise) const { return mean + log_std.exp() * noise; }

at::Tensor ActionDistribution::rsample_straight_through(at::Generator& gen, double temperature) const {
  if (!discrete) throw std::logic_error("straight-through Gumbel-softmax is for categorical policies");
  at::Tensor gumbel;
  {
    torch::NoGradGuard no_grad;
    auto u = at::rand(logits.sizes(), gen, logits.options().device(at::kCPU)).to(logits.device());
    gumbel = -(-u.clamp(1e-20, 1.0).log()).log();
  }
  auto soft = torch::softmax((logits + gumbel) / temperature, 1);
  auto hard = torch::one_hot(soft.argmax(1), logits.size(1)).to(soft.scalar_type());
  return hard - soft.detach() + soft;
}

at::Tensor ActionDistribution::mode() const { return discrete ? logits.argmax(1) : mean; }

at::Tensor ActionDistribution::log_prob(const at::Tensor& action) const {
  if (discrete) return torch::log_softmax(logits, 1).gather(1, action.reshape({-1, 1}).to(at::kLong)).squeeze(1);
  auto z = (action - mean) / log_std.exp();
  return (-0.5 * z * z - log_std - 0.5 * std::log(2 * M_PI)).sum(1);
}

at::Tensor ActionDistribution::entropy() const {
  if (discrete) {
    auto lp = torch::log_softmax(logits, 1);
    return -(lp.exp() * lp).sum(1);
  }
  return (0.5 + 0.5 * std::log(2 * M_PI) + log_std).sum(1).expand({mean.size(0)});
}

at::Tensor ActionDistribution::kl(const ActionDistribution& q) const {
  if (discrete) {
    auto lp = torch::log_softmax(logits, 1), lq = torch::log_softmax(q.logits, 1);
    return (lp.exp() * (lp - lq)).sum(1);
  }
  auto vp = (2 * log_std).exp(), vq = (2 * q.log_std).exp();
  return (q.log_std - log_std + (vp + (mean - q.mean).pow(2)) / (2 * vq) - 0.5).sum(1);
}

PpoNetworks::PpoNetworks(const PPO::Config& c, const EnvironmentSpec& s, c10::Device d, std::uint64_t seed,
                         std::shared_ptr<const Physics> p)
    : config(c), spec(s), physics(std::move(p)), device(d), discrete(s.action_space.is_discrete()),
      generator(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  if (s.observation_space.is_discrete()) throw std::invalid_argument("PPO needs a Box observation space");
  const std::int64_t obs_dim = s.observation_space.flat_size();
  action_dim = discrete ? s.action_space.n : s.action_space.flat_size();
  actor = make_mlp(obs_dim, c.actor_hidden, action_dim, c.actor_activation);
  critic = make_mlp(obs_dim + (c.critic_uses_previous_action ? action_dim : 0), c.critic_hidden, 1, c.critic_activation);
  if (c.orthogonal_init) {
    torch::NoGradGuard no_grad;
    auto initialise = [](torch::nn::Sequential& net, double output_gain) {
      std::vector<torch::nn::Linear> layers;
      for (auto& m : net->children())
        if (auto linear = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) layers.emplace_back(linear);
      for (std::size_t i = 0; i < layers.size(); ++i) {
        torch::nn::init::orthogonal_(layers[i]->weight, i + 1 == layers.size() ? output_gain : std::sqrt(2.0));
        layers[i]->bias.zero_();
      }
    };
    initialise(actor, 0.01);
    initialise(critic, 1.0);
  }
  actor->to(device);
  critic->to(device);
  log_std = torch::full({action_dim}, c.initial_log_std, torch::TensorOptions().device(device)).requires_grad_(!discrete);
  std::vector<torch::Tensor> actor_params = actor->parameters();
  if (!discrete) actor_params.push_back(log_std);
  actor_optimizer = std::make_unique<FlatAdamW>(actor_params, c.lr_actor, c.weight_decay);
  critic_optimizer = std::make_unique<FlatAdamW>(critic->parameters(), c.lr_critic, c.weight_decay);
  if (c.host_kernels && HostNetworks::supported(*this)) host = std::make_unique<HostNetworks>(*this);
}

ActionDistribution PpoNetworks::policy(const at::Tensor& observation) const {
  ActionDistribution d;
  d.discrete = discrete;
  auto out = actor->forward(observation);
  if (discrete) {
    d.logits = out;
  } else {
    d.mean = out;
    d.log_std = log_std.expand_as(out);
  }
  return d;
}

at::Tensor PpoNetworks::encode_action(const at::Tensor& action) const {
  if (discrete) {
    if (at::isFloatingType(action.scalar_type())) return action;  // already one-hot / relaxed
    return torch::one_hot(action.to(at::kLong), action_dim).to(at::kFloat);
  }
  return action.reshape({action.size(0), action_dim}).to(at::kFloat);
}

at::Tensor PpoNetworks::value(const at::Tensor& observation, const at::Tensor& previous_action) const {
  auto in = config.critic_uses_previous_action ? torch::cat({observation, previous_action}, 1) : observation;
  return critic->forward(in).squeeze(1);
}

at::Tensor PpoNetworks::to_environment(const at::Tensor& action) const {
  if (discrete) return action.to(at::kCPU, at::kLong);
  if (action.is_cpu() && action.scalar_type() == at::kFloat) {  // in one pass, as the tensor ops below
    auto clipped = action.contiguous().clone();
    float* a = clipped.data_ptr<float>();
    const std::int64_t A = action_dim, rows = clipped.numel() / A;
    for (std::int64_t i = 0; i < rows; ++i)
      for (std::int64_t k = 0; k < A; ++k)
        a[i * A + k] = std::max(std::min(a[i * A + k], static_cast<float>(spec.action_space.high[k])),
                                static_cast<float>(spec.action_space.low[k]));
    return clipped;
  }
  auto lo = torch::tensor(spec.action_space.low, torch::TensorOptions().dtype(at::kFloat).device(action.device()));
  auto hi = torch::tensor(spec.action_space.high, torch::TensorOptions().dtype(at::kFloat).device(action.device()));
  return torch::max(torch::min(action, hi), lo).to(at::kCPU);
}

at::Tensor observe_states(const PpoNetworks& n, const at::Tensor& x) {
  if (n.spec.layout == ObservationLayout::generalized) return x.to(at::kFloat);
  if (!n.physics) throw std::logic_error(n.spec.id + ": no physics to observe imagined states with");
  return n.physics->observe(x).to(at::kFloat);
}

at::Tensor clip_to_box(const PpoNetworks& n, const at::Tensor& a) {
  auto lo = torch::tensor(n.spec.action_space.low, a.options()).to(a.device());
  auto hi = torch::tensor(n.spec.action_space.high, a.options()).to(a.device());
  return torch::max(torch::min(a, hi), lo);
}

at::Tensor PolicyActor::physical_input(const at::Tensor& x) const {
  auto dist = n_.policy(observe_states(n_, x));
  at::Tensor u = n_.discrete ? athletes::physical_input(n_.spec, torch::softmax(dist.logits, 1)) : clip_to_box(n_, dist.mean);
  return u.to(x.scalar_type());
}

// ---- the agent --------------------------------------------------------------------------------------

PPO::PPO(const Config& config, BuildContext& ctx) : config_(config), ctx_(ctx) {
  if (!ctx.env) throw std::invalid_argument("PPO needs the environment's spaces (build it with an environment)");
  nets_ = std::make_unique<PpoNetworks>(config, *ctx.env, ctx.device, ctx.seed, ctx.physics);
  actor_ = std::make_unique<PolicyActor>(*nets_);
  for (std::size_t i = 0; i < config.updaters.size(); ++i) {
    BuildContext c = ctx.child("updaters." + std::to_string(i));
    updaters_.push_back(config.updaters[i].build(c));
  }
  auto& n = *nets_;
  const std::int64_t T = config.rollout_steps, B = ctx.env->num_envs, O = ctx.env->observation_space.flat_size();
  const auto f = torch::TensorOptions().dtype(at::kFloat).device(ctx.device);
  n.obs = torch::zeros({T, B, O}, f);
  n.act = n.discrete ? torch::zeros({T, B}, f.dtype(at::kLong)) : torch::zeros({T, B, n.action_dim}, f);
  n.prev_act = torch::zeros({T, B, n.action_dim}, f);
  n.logp = torch::zeros({T, B}, f);
  n.val = torch::zeros({T, B}, f);
  n.rew = torch::zeros({T, B}, f.dtype(at::kDouble));
  n.term = torch::zeros({T, B}, f.dtype(at::kBool));
  n.trunc = torch::zeros({T, B}, f.dtype(at::kBool));
  n.boot_value = torch::zeros({T, B}, f);
  if (!ctx.env->coordinates.names.empty())
    n.states = torch::zeros({T, B, static_cast<std::int64_t>(2 * ctx.env->coordinates.size())}, f.dtype(at::kDouble));
  n.last_action = torch::zeros({B, n.action_dim}, f);
}

void PPO::ensure_rows(std::int64_t rows, std::int64_t envs) {
  auto& n = *nets_;
  std::vector<at::Tensor*> all{&n.obs, &n.act, &n.prev_act, &n.logp, &n.val, &n.rew, &n.term, &n.trunc, &n.boot_value};
  if (n.states.defined()) all.push_back(&n.states);
  if (n.obs.size(1) != envs) {
    if (n.t != 0) throw std::logic_error("PPO: the number of environments changed in the middle of a rollout");
    for (auto* t : all) {
      auto shape = t->sizes().vec();
      shape[1] = envs;
      *t = torch::zeros(shape, t->options());
    }
  }
  const std::int64_t capacity = n.obs.size(0);
  if (rows <= capacity) return;
  const std::int64_t grown = std::max(rows, 2 * capacity);
  for (auto* t : all) {
    auto shape = t->sizes().vec();
    shape[0] = grown - capacity;
    *t = torch::cat({*t, torch::zeros(shape, t->options())});
  }
}

void PPO::begin_episodes() {
  auto& n = *nets_;
  n.has_pending = false;
  n.last_action = torch::Tensor();
}

TensorMap PPO::episode_state() const {
  const auto& n = *nets_;
  TensorMap s;
  if (n.last_action.defined()) s["last_action"] = n.last_action.clone();
  if (!n.has_pending) return s;
  s["pending.obs"] = n.pending_obs;
  s["pending.act"] = n.pending_act;
  s["pending.prev"] = n.pending_prev;
  s["pending.logp"] = n.pending_logp;
  s["pending.val"] = n.pending_val;
  if (n.pending_state.defined()) s["pending.state"] = n.pending_state;
  return s;
}

void PPO::restore_episode(const TensorMap& s) {
  auto& n = *nets_;
  auto get = [&](const char* k) { auto it = s.find(k); return it == s.end() ? torch::Tensor() : it->second; };
  n.last_action = get("last_action");
  n.has_pending = s.count("pending.obs") != 0;
  n.pending_obs = get("pending.obs");
  n.pending_act = get("pending.act");
  n.pending_prev = get("pending.prev");
  n.pending_logp = get("pending.logp");
  n.pending_val = get("pending.val");
  n.pending_state = get("pending.state");
}

void PPO::discard_rollout() { nets_->t = 0; }

const Actor* PPO::actor() const { return actor_.get(); }

PPO::~PPO() = default;

at::Tensor PPO::step(const StepResult& result) {
  if (can_use_host(result)) return step_on_host(result);
  torch::NoGradGuard no_grad;
  auto& n = *nets_;
  const auto dev = ctx_.device;
  const std::int64_t B = result.observation.size(0);
  if (!n.last_action.defined() || n.last_action.size(0) != B)
    n.last_action = torch::zeros({B, n.action_dim}, torch::TensorOptions().dtype(at::kFloat).device(dev));
  if (n.has_pending) {
    // The reply to the pending action completes row t (Alg. 8's row indexing: r_{t+1} with o_t).
    const auto t = n.t;
    ensure_rows(t + 1, B);
    if (n.states.defined() && n.pending_state.defined()) n.states[t].copy_(n.pending_state);
    n.obs[t].copy_(n.pending_obs);
    n.act[t].copy_(n.pending_act);
    n.prev_act[t].copy_(n.pending_prev);
    n.logp[t].copy_(n.pending_logp);
    n.val[t].copy_(n.pending_val);
    n.rew[t].copy_(result.reward.to(dev));
    auto term = result.terminated.to(dev), trunc = result.truncated.to(dev);
    n.term[t].copy_(term);
    n.trunc[t].copy_(trunc);
    // Truncated episodes bootstrap from the last observation before the auto-reset.
    auto truncated_only = trunc.logical_and(term.logical_not());
    if (truncated_only.any().item<bool>()) {
      auto final_obs = result.final_observation.to(dev);
      n.boot_value[t].copy_(n.value(final_obs, n.encode_action(n.pending_act)));
    } else {
      n.boot_value[t].zero_();
    }
    n.t += 1;
    // Episodes that ended start again with "no previous action".
    auto done = term.logical_or(trunc).unsqueeze(1);
    n.last_action = torch::where(done, torch::zeros_like(n.last_action), n.encode_action(n.pending_act));
  }
  auto obs = result.observation.to(dev);
  auto dist = n.policy(obs);
  auto action = dist.sample(n.generator);
  n.pending_obs = obs.clone();
  n.pending_act = action;
  n.pending_prev = n.last_action.clone();
  n.pending_logp = dist.log_prob(action);
  n.pending_val = n.value(obs, n.last_action);
  n.pending_state = result.state.defined() ? result.state.to(dev).clone() : torch::Tensor();
  n.has_pending = true;
  return n.to_environment(action);
}

at::Tensor PPO::act(const at::Tensor& observation, bool deterministic) {
  if (nets_->host && observation.is_cpu() && observation.scalar_type() == at::kFloat)
    return act_on_host(observation, deterministic);
  torch::NoGradGuard no_grad;
  auto dist = nets_->policy(observation.to(ctx_.device));
  return nets_->to_environment(deterministic ? dist.mode() : dist.sample(nets_->generator));
}

// ---- the same steps through HostNetworks ------------------------------------------------------------

namespace {

// dst[t] = src. A memcpy for host tensors of one type: a rollout step writes ten rows, and as
// tensor operations that is ~20 dispatches, more than the step's arithmetic.
void write_row(at::Tensor& dst, std::int64_t t, const at::Tensor& src) {
  const std::int64_t row = dst.numel() / std::max<std::int64_t>(dst.size(0), 1);
  if (dst.is_cpu() && src.is_cpu() && dst.scalar_type() == src.scalar_type() && dst.is_contiguous() &&
      src.is_contiguous() && src.numel() == row) {
    std::memcpy(static_cast<char*>(dst.data_ptr()) + t * row * dst.element_size(), src.data_ptr(),
                static_cast<std::size_t>(row * dst.element_size()));
  } else {
    dst[t].copy_(src);
  }
}

at::Tensor host_float(const at::Tensor& x) { return x.to(at::kCPU, at::kFloat).contiguous(); }

}  // namespace

bool PPO::can_use_host(const StepResult& result) const {
  return nets_->host && result.observation.is_cpu() && result.observation.scalar_type() == at::kFloat;
}

// step() with the policy and critic evaluated by HostNetworks and the rollout rows written in
// place; the same random draws as the autograd path (one at::rand / at::randn per step).
at::Tensor PPO::step_on_host(const StepResult& result) {
  torch::NoGradGuard no_grad;
  auto& n = *nets_;
  auto& host = *n.host;
  const std::int64_t B = result.observation.size(0), A = n.action_dim;
  const auto f32 = torch::TensorOptions().dtype(at::kFloat);
  if (!n.last_action.defined() || n.last_action.size(0) != B) n.last_action = torch::zeros({B, A}, f32);
  n.last_action = n.last_action.contiguous();
  // The critic's encoding of the pending action: one-hot for discrete, the action itself otherwise.
  auto encode_pending = [&]() {
    if (!n.discrete) return host_float(n.pending_act);
    auto one_hot = torch::zeros({B, A}, f32);
    const auto act = n.pending_act.to(at::kLong).contiguous();
    for (std::int64_t e = 0; e < B; ++e) one_hot.data_ptr<float>()[e * A + act.data_ptr<std::int64_t>()[e]] = 1.0f;
    return one_hot;
  };
  if (n.has_pending) {
    // The reply to the pending action completes row t (Alg. 8's row indexing: r_{t+1} with o_t).
    const auto t = n.t;
    ensure_rows(t + 1, B);
    if (n.states.defined() && n.pending_state.defined()) write_row(n.states, t, n.pending_state);
    write_row(n.obs, t, n.pending_obs);
    write_row(n.act, t, n.pending_act);
    write_row(n.prev_act, t, n.pending_prev);
    write_row(n.logp, t, n.pending_logp);
    write_row(n.val, t, n.pending_val);
    write_row(n.rew, t, result.reward.to(at::kDouble));
    write_row(n.term, t, result.terminated.to(at::kBool));
    write_row(n.trunc, t, result.truncated.to(at::kBool));
    const bool* term = n.term[t].data_ptr<bool>();
    const bool* trunc = n.trunc[t].data_ptr<bool>();
    const auto encoded = encode_pending();
    // Truncated episodes bootstrap from the last observation before the auto-reset.
    bool any_truncated_only = false;
    for (std::int64_t e = 0; e < B; ++e) any_truncated_only |= trunc[e] && !term[e];
    float* boot = n.boot_value[t].data_ptr<float>();
    if (any_truncated_only) {
      const auto final_obs = host_float(result.final_observation);
      const float* v = host.value(final_obs.data_ptr<float>(), encoded.data_ptr<float>(), B);
      std::copy(v, v + B, boot);
    } else {
      std::fill(boot, boot + B, 0.0f);
    }
    n.t += 1;
    // Episodes that ended start again with "no previous action".
    float* last = n.last_action.data_ptr<float>();
    const float* enc = encoded.data_ptr<float>();
    for (std::int64_t e = 0; e < B; ++e)
      for (std::int64_t j = 0; j < A; ++j) last[e * A + j] = term[e] || trunc[e] ? 0.0f : enc[e * A + j];
  }
  auto obs = result.observation.contiguous().clone();  // the environment may reuse its buffer
  const float* out = host.policy(obs.data_ptr<float>(), B);
  auto logp = torch::empty({B}, f32);
  at::Tensor action;
  if (n.discrete) {
    const auto uniform = at::rand({B, A}, n.generator, f32);
    action = torch::empty({B}, torch::TensorOptions().dtype(at::kLong));
    sample_categorical(out, uniform.data_ptr<float>(), B, A, action.data_ptr<std::int64_t>(), logp.data_ptr<float>());
  } else {
    const auto normal = at::randn({B, A}, n.generator, f32);
    action = torch::empty({B, A}, f32);
    sample_gaussian(out, host.log_std(), normal.data_ptr<float>(), B, A, action.data_ptr<float>(), logp.data_ptr<float>());
  }
  auto value = torch::empty({B}, f32);
  const float* v = host.value(obs.data_ptr<float>(), n.last_action.data_ptr<float>(), B);
  std::copy(v, v + B, value.data_ptr<float>());
  n.pending_obs = obs;
  n.pending_act = action;
  n.pending_prev = n.last_action.clone();
  n.pending_logp = logp;
  n.pending_val = value;
  n.pending_state = result.state.defined() ? result.state.clone() : torch::Tensor();
  n.has_pending = true;
  return n.to_environment(action);
}

at::Tensor PPO::act_on_host(const at::Tensor& observation, bool deterministic) {
  torch::NoGradGuard no_grad;
  auto& n = *nets_;
  const auto obs = observation.contiguous();
  const std::int64_t B = obs.size(0), A = n.action_dim;
  const auto f32 = torch::TensorOptions().dtype(at::kFloat);
  const float* out = n.host->policy(obs.data_ptr<float>(), B);
  at::Tensor action;
  if (n.discrete) {
    action = torch::empty({B}, torch::TensorOptions().dtype(at::kLong));
    std::int64_t* a = action.data_ptr<std::int64_t>();
    if (deterministic) {
      for (std::int64_t e = 0; e < B; ++e) a[e] = std::max_element(out + e * A, out + (e + 1) * A) - (out + e * A);
    } else {
      const auto uniform = at::rand({B, A}, n.generator, f32);
      std::vector<float> logp(static_cast<std::size_t>(B));
      sample_categorical(out, uniform.data_ptr<float>(), B, A, a, logp.data());
    }
  } else {
    action = torch::empty({B, A}, f32);
    if (deterministic) {
      std::copy(out, out + B * A, action.data_ptr<float>());
    } else {
      const auto normal = at::randn({B, A}, n.generator, f32);
      std::vector<float> logp(static_cast<std::size_t>(B));
      sample_gaussian(out, n.host->log_std(), normal.data_ptr<float>(), B, A, action.data_ptr<float>(), logp.data());
    }
  }
  return n.to_environment(action);
}

bool PPO::ready() const { return nets_->t >= config_.rollout_steps; }

// Alg. 8 (Monte-Carlo returns) or GAE(λ), then Alg. 9 (standardise, advantages against v_old).
// Computed on the host for any device: T·B numbers in a backward recursion per environment,
// where a tensor operation per time step would cost more than the arithmetic.
void PPO::compute_targets() {
  torch::NoGradGuard no_grad;
  auto& n = *nets_;
  const std::int64_t T = n.t, B = n.rew.size(1);
  const double gamma = config_.gamma, lambda = config_.gae_lambda;
  const double mu = n.return_mean, sigma = n.return_std;
  auto host = [&](const at::Tensor& x, at::ScalarType type) { return x.narrow(0, 0, T).to(at::kCPU, type).contiguous(); };
  const auto rew_t = host(n.rew, at::kDouble), term_t = host(n.term, at::kBool), trunc_t = host(n.trunc, at::kBool);
  const auto boot_t = host(n.boot_value, at::kFloat), val_t = host(n.val, at::kFloat);
  const auto last_t = n.pending_val.to(at::kCPU, at::kFloat).contiguous();  // v(o_T): the buffer ends mid-episode
  const double* rew = rew_t.data_ptr<double>();
  const bool* term = term_t.data_ptr<bool>();
  const bool* trunc = trunc_t.data_ptr<bool>();
  const float* boot = boot_t.data_ptr<float>();
  const float* val = val_t.data_ptr<float>();
  const float* last = last_t.data_ptr<float>();
  // Values on the raw return scale: the critic predicts standardised returns.
  auto raw = [&](float v) { return static_cast<double>(v) * sigma + mu; };
  std::vector<double> raw_values(static_cast<std::size_t>(T * B)), raw_boot(raw_values.size()), raw_last(static_cast<std::size_t>(B));
  for (std::size_t i = 0; i < raw_values.size(); ++i) {
    raw_values[i] = raw(val[i]);
    raw_boot[i] = raw(boot[i]);
  }
  for (std::int64_t e = 0; e < B; ++e) raw_last[static_cast<std::size_t>(e)] = raw(last[e]);
  RolloutRewards rollout;
  rollout.steps = T;
  rollout.envs = B;
  rollout.reward = rew;
  rollout.terminated = term;
  rollout.truncated = trunc;
  rollout.bootstrap = raw_boot.data();
  rollout.last_value = raw_last.data();
  const std::vector<double> returns = config_.returns == ReturnEstimator::monte_carlo
                                          ? monte_carlo_returns(rollout, gamma)
                                          : gae_returns(rollout, raw_values.data(), gamma, lambda);
  const std::size_t count = returns.size();
  double r_mean = 0;
  for (double r : returns) r_mean += r;
  r_mean /= static_cast<double>(count);
  double r_std = 1.0;
  if (count > 1) {
    double squares = 0;
    for (double r : returns) squares += (r - r_mean) * (r - r_mean);
    r_std = std::sqrt(squares / static_cast<double>(count - 1));
  }
  // The critic's new scale: the batch's (Alg. 9), or (0, 1) when it regresses raw returns.
  const double center = config_.standardize_returns ? r_mean : 0.0;
  const double scale = config_.standardize_returns ? r_std + 1e-8 : 1.0;
  auto standardised = torch::empty({T * B}, torch::TensorOptions().dtype(at::kFloat));
  auto advantages = torch::empty({T * B}, torch::TensorOptions().dtype(at::kFloat));
  float* st = standardised.data_ptr<float>();
  float* adv = advantages.data_ptr<float>();
  for (std::size_t i = 0; i < count; ++i) {
    st[i] = static_cast<float>((returns[i] - center) / scale);
    // Alg. 9: R̃ − v_old (Monte Carlo); GAE's advantages on the same scale.
    adv[i] = config_.returns == ReturnEstimator::monte_carlo ? st[i] - val[i]
                                                             : static_cast<float>((returns[i] - raw_values[i]) / scale);
  }
  if (config_.normalize_advantages) {
    double a_mean = 0, a_squares = 0;
    for (std::size_t i = 0; i < count; ++i) a_mean += adv[i];
    a_mean /= static_cast<double>(count);
    for (std::size_t i = 0; i < count; ++i) a_squares += (adv[i] - a_mean) * (adv[i] - a_mean);
    const double a_std = count > 1 ? std::sqrt(a_squares / static_cast<double>(count - 1)) : 0.0;
    for (std::size_t i = 0; i < count; ++i) adv[i] = static_cast<float>((adv[i] - a_mean) / (a_std + 1e-8));
  }
  auto& b = n.batch;
  auto rows = [&](const at::Tensor& x) { return x.narrow(0, 0, T); };
  b.observations = rows(n.obs).reshape({-1, n.obs.size(2)}).contiguous();
  b.actions = (n.discrete ? rows(n.act).reshape({T * B}) : rows(n.act).reshape({-1, n.action_dim})).contiguous();
  b.previous_actions = rows(n.prev_act).reshape({-1, n.action_dim}).contiguous();
  b.log_probs = rows(n.logp).reshape({T * B}).contiguous();
  b.values = rows(n.val).reshape({T * B}).contiguous();
  b.states = n.states.defined() ? rows(n.states).reshape({-1, n.states.size(2)}) : torch::Tensor();
  b.returns = standardised.to(ctx_.device);
  b.advantages = advantages.to(ctx_.device);
  n.return_mean = center;
  n.return_std = scale;
}

void PPO::apply_learning_rate_schedule() {
  if (!config_.cosine_restart_period) return;
  // Cosine annealing with warm restarts, per update.
  double period = static_cast<double>(*config_.cosine_restart_period), t = static_cast<double>(nets_->updates);
  while (t >= period) {
    t -= period;
    period *= config_.cosine_period_mult;
  }
  const double factor = config_.lr_min_fraction + (1 - config_.lr_min_fraction) * 0.5 * (1 + std::cos(M_PI * t / period));
  nets_->actor_optimizer->set_lr(config_.lr_actor * factor);
  nets_->critic_optimizer->set_lr(config_.lr_critic * factor);
}

Metrics PPO::update(UpdateContext& context) {
  // Whatever rows are recorded (a runner waits for ready(); a planning rollout may be shorter).
  if (nets_->t == 0) return {};
  compute_targets();
  apply_learning_rate_schedule();
  Metrics metrics;
  for (std::size_t i = 0; i < updaters_.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    Metrics m = updaters_[i]->update(*nets_, context);
    merge_metrics(metrics, m, config_.updaters[i].type() == "Proximal" ? "" : config_.updaters[i].type());
    // Each updater's share of the update (LBPO's wall-time split: proximal vs dreaming).
    metrics["time." + config_.updaters[i].type()] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  metrics["return_scale"] = nets_->return_std;
  nets_->t = 0;
  nets_->updates += 1;
  return metrics;
}

namespace {
void save_module(const torch::nn::Module& m, TensorMap& out, const std::string& prefix) {
  for (const auto& p : m.named_parameters()) out[prefix + p.key()] = p.value().detach().cpu().clone();
}
void load_module(torch::nn::Module& m, const TensorMap& in, const std::string& prefix) {
  torch::NoGradGuard no_grad;
  for (auto& p : m.named_parameters()) p.value().copy_(require(in, prefix + p.key()));
}
}  // namespace

void PPO::save(TensorMap& out, const std::string& prefix) const {
  const auto& n = *nets_;
  save_module(*n.actor, out, prefix + "actor.");
  save_module(*n.critic, out, prefix + "critic.");
  out[prefix + "log_std"] = n.log_std.detach().cpu().clone();
  n.actor_optimizer->save(out, prefix + "actor_optimizer.");
  n.critic_optimizer->save(out, prefix + "critic_optimizer.");
  out[prefix + "generator"] = n.generator.get_state();
  for (const auto& [name, t] : std::map<std::string, at::Tensor>{
           {"obs", n.obs}, {"act", n.act}, {"prev_act", n.prev_act}, {"logp", n.logp}, {"val", n.val}, {"rew", n.rew},
           {"term", n.term}, {"trunc", n.trunc}, {"boot_value", n.boot_value}, {"last_action", n.last_action},
           {"states", n.states}})
    if (t.defined()) out[prefix + "buffer." + name] = t.cpu().clone();
  if (n.has_pending) {
    out[prefix + "pending.obs"] = n.pending_obs.cpu();
    out[prefix + "pending.act"] = n.pending_act.cpu();
    out[prefix + "pending.prev"] = n.pending_prev.cpu();
    out[prefix + "pending.logp"] = n.pending_logp.cpu();
    out[prefix + "pending.val"] = n.pending_val.cpu();
    if (n.pending_state.defined()) out[prefix + "pending.state"] = n.pending_state.cpu();
  }
  out[prefix + "counters"] = torch::tensor({n.t, n.updates, static_cast<std::int64_t>(n.has_pending)}, at::kLong);
  out[prefix + "return_scale"] = torch::tensor({n.return_mean, n.return_std}, at::kDouble);
  for (std::size_t i = 0; i < updaters_.size(); ++i) updaters_[i]->save(out, prefix + "updaters." + std::to_string(i) + ".");
}

void PPO::load(const TensorMap& in, const std::string& prefix) {
  auto& n = *nets_;
  load_module(*n.actor, in, prefix + "actor.");
  load_module(*n.critic, in, prefix + "critic.");
  {
    torch::NoGradGuard no_grad;
    n.log_std.copy_(require(in, prefix + "log_std"));
  }
  n.actor_optimizer->load(in, prefix + "actor_optimizer.");
  n.critic_optimizer->load(in, prefix + "critic_optimizer.");
  n.generator.set_state(require(in, prefix + "generator"));
  for (auto& [name, t] : std::vector<std::pair<const char*, at::Tensor*>>{
           {"obs", &n.obs}, {"act", &n.act}, {"prev_act", &n.prev_act}, {"logp", &n.logp}, {"val", &n.val},
           {"rew", &n.rew}, {"term", &n.term}, {"trunc", &n.trunc}, {"boot_value", &n.boot_value},
           {"last_action", &n.last_action}, {"states", &n.states}})
    if (in.count(prefix + "buffer." + name)) *t = require(in, prefix + "buffer." + name).to(ctx_.device).clone();
  auto counters = require(in, prefix + "counters");
  n.t = counters[0].item<std::int64_t>();
  n.updates = counters[1].item<std::int64_t>();
  n.has_pending = counters[2].item<std::int64_t>() != 0;
  if (n.has_pending) {
    const auto dev = ctx_.device;
    n.pending_obs = require(in, prefix + "pending.obs").to(dev);
    n.pending_act = require(in, prefix + "pending.act").to(dev);
    n.pending_prev = require(in, prefix + "pending.prev").to(dev);
    n.pending_logp = require(in, prefix + "pending.logp").to(dev);
    n.pending_val = require(in, prefix + "pending.val").to(dev);
    if (in.count(prefix + "pending.state")) n.pending_state = require(in, prefix + "pending.state").to(dev);
  }
  auto scale = require(in, prefix + "return_scale");
  n.return_mean = scale[0].item<double>();
  n.return_std = scale[1].item<double>();
  for (std::size_t i = 0; i < updaters_.size(); ++i) updaters_[i]->load(in, prefix + "updaters." + std::to_string(i) + ".");
}

ATHLETES_REGISTER(Agent, PPO, "PPO");

}  // namespace athletes
