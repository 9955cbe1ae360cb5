#include "algorithms/ppo/actor_critic.hpp"

#include <torch/torch.h>

#include <cmath>

#include "athletes/numerics/host_jet.hpp"
#include "athletes/numerics/host_mlp_function.hpp"
#include "athletes/numerics/host_mlp_hessian.hpp"
#include "athletes/numerics/host_mlp_jet.hpp"
#include "athletes/physics.hpp"
#include "athletes/rollout.hpp"

namespace athletes {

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

namespace {

// Orthogonal weights (gain √2 in hidden layers, `output_gain` for the last) and zero biases, as
// Stable-Baselines3 and CleanRL start.
void orthogonal_init(torch::nn::Sequential& net, double output_gain) {
  torch::NoGradGuard no_grad;
  std::vector<torch::nn::Linear> layers;
  for (auto& m : net->children())
    if (auto linear = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) layers.emplace_back(linear);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    torch::nn::init::orthogonal_(layers[i]->weight, i + 1 == layers.size() ? output_gain : std::sqrt(2.0));
    layers[i]->bias.zero_();
  }
}

}  // namespace

PolicyImpl::PolicyImpl(std::int64_t observations, const std::vector<std::int64_t>& hidden, const Space& action_space,
                       Activation activation, double initial_log_std) {
  const bool discrete = action_space.is_discrete();
  const std::int64_t outputs = discrete ? action_space.n : action_space.flat_size();
  net = register_module("net", make_mlp(observations, hidden, outputs, activation));
  if (!discrete) log_std = register_parameter("log_std", torch::full({outputs}, initial_log_std));
}

ActionDistribution PolicyImpl::forward(const at::Tensor& observation) { return distribution(net->forward(observation)); }

ActionDistribution PolicyImpl::distribution(const at::Tensor& out) const {
  ActionDistribution d;
  d.discrete = !log_std.defined();
  if (d.discrete) {
    d.logits = out;
  } else {
    d.mean = out;
    d.log_std = log_std.expand_as(out);
  }
  return d;
}

std::vector<at::Tensor> PolicyImpl::flat_parameters() const {
  std::vector<at::Tensor> p = net->parameters();
  if (log_std.defined()) p.push_back(log_std);
  return p;
}

CriticImpl::CriticImpl(std::int64_t observations, std::int64_t action_width, const std::vector<std::int64_t>& hidden,
                       Activation activation, bool uses_previous)
    : uses_previous_action(uses_previous) {
  net = register_module("net", make_mlp(observations + (uses_previous ? action_width : 0), hidden, 1, activation));
}

at::Tensor CriticImpl::forward(const at::Tensor& observation, const at::Tensor& previous_action) {
  return net->forward(input(observation, previous_action)).squeeze(1);
}

at::Tensor CriticImpl::input(const at::Tensor& observation, const at::Tensor& previous_action) const {
  return uses_previous_action ? torch::cat({observation, previous_action}, 1) : observation;
}

ActorCritic::ActorCritic(const PPO::Config& c, const EnvironmentSpec& s, c10::Device d, std::shared_ptr<const Physics> p)
    : config(c), spec(s), physics(std::move(p)), device(d), discrete(s.action_space.is_discrete()) {
  if (s.observation_space.is_discrete()) throw std::invalid_argument("PPO needs a Box observation space");
  const std::int64_t obs_dim = s.observation_space.flat_size();
  action_dim = discrete ? s.action_space.n : s.action_space.flat_size();
  actor = Policy(obs_dim, c.actor_hidden, s.action_space, c.actor_activation, c.initial_log_std);
  critic = Critic(obs_dim, action_dim, c.critic_hidden, c.critic_activation, c.critic_uses_previous_action);
  if (c.orthogonal_init) {
    orthogonal_init(actor->net, 0.01);
    orthogonal_init(critic->net, 1.0);
  }
  actor->to(device);
  critic->to(device);
  actor_optimizer = std::make_unique<FlatAdamW>(actor->flat_parameters(), c.lr_actor, c.weight_decay);
  critic_optimizer = std::make_unique<FlatAdamW>(critic->parameters(), c.lr_critic, c.weight_decay);
  if (c.host_kernels && HostNetworks::supported(*this)) host = std::make_unique<HostNetworks>(*this);
}

at::Tensor ActorCritic::encode_action(const at::Tensor& action) const { return athletes::encode_action(spec.action_space, action); }

at::Tensor ActorCritic::to_environment(const at::Tensor& action) const {
  if (discrete) return action.to(at::kCPU, at::kLong);
  if (action.is_cpu() && action.scalar_type() == at::kFloat) {  // in one pass, as the tensor ops below
    // Written into a fresh tensor straight from the source (a clone first was 5 % of a
    // 4-environment PPO run, perf).
    const at::Tensor source = action.contiguous();
    at::Tensor clipped = at::empty(source.sizes(), source.options());
    const float* in = source.data_ptr<float>();
    float* a = clipped.data_ptr<float>();
    const std::int64_t A = action_dim, rows = clipped.numel() / A;
    for (std::int64_t i = 0; i < rows; ++i)
      for (std::int64_t k = 0; k < A; ++k)
        a[i * A + k] = std::max(std::min(in[i * A + k], static_cast<float>(spec.action_space.high[k])),
                                static_cast<float>(spec.action_space.low[k]));
    return clipped;
  }
  auto lo = torch::tensor(spec.action_space.low, torch::TensorOptions().dtype(at::kFloat).device(action.device()));
  auto hi = torch::tensor(spec.action_space.high, torch::TensorOptions().dtype(at::kFloat).device(action.device()));
  return torch::max(torch::min(action, hi), lo).to(at::kCPU);
}

at::Tensor ActorCritic::clip_to_box(const at::Tensor& a) const {
  auto lo = torch::tensor(spec.action_space.low, a.options()).to(a.device());
  auto hi = torch::tensor(spec.action_space.high, a.options()).to(a.device());
  return torch::max(torch::min(a, hi), lo);
}

at::Tensor ActorCritic::observe_states(const at::Tensor& x) const {
  // In the networks' dtype: float32 in training; a float64 copy (derivative checks) keeps float64.
  const auto dtype = actor->net->parameters().front().scalar_type();
  if (spec.layout == ObservationLayout::generalized) return x.to(dtype);
  if (!physics) throw std::logic_error(spec.id + ": no physics to observe imagined states with");
  return physics->observe(x).to(dtype);
}

Jet ActorCritic::observe_states(const Jet& x) const {
  const auto dtype = actor->net->parameters().front().scalar_type();
  if (spec.layout == ObservationLayout::generalized) return x.to(dtype);
  if (!physics) throw std::logic_error(spec.id + ": no physics to observe imagined states with");
  // Planning's imagined steps record no graph: there the jet is taken on host memory, where the
  // physics writes its observation in HostJet's ops too, instead of ~30 small ATen operators (25
  // of a planning step's ~146 µs at 32 rows, measured with perf on the default run).
  if (config.host_kernels && !x.needs_graph() && x.on_host_float()) {
    HostJet observed;
    if (physics->observe_host_jet(to_host(x), observed)) return from_host(observed).to(dtype);
  }
  return physics->observe_jet(x).to(dtype);
}

namespace {

// A make_mlp network's layers as the host kernels take them.
MlpJetLayers jet_layers(const torch::nn::Sequential& net, Activation activation) {
  MlpJetLayers layers{{}, {}, activation, torch::nn::LeakyReLUOptions().negative_slope()};
  for (const auto& m : net->children())
    if (const auto linear = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) {
      layers.weights.push_back(linear->weight);
      layers.biases.push_back(linear->bias);
    }
  return layers;
}

// A make_mlp network's forward pass on jets (Linear layers and the activations make_mlp builds):
// on the host kernels where they serve (`host`), else composed of the jet ops, the reference.
Jet mlp_jet(const torch::nn::Sequential& net, Jet h, Activation activation, bool host) {
  if (host) {
    const MlpJetLayers layers = jet_layers(net, activation);
    if (host_mlp_jet_serves(h, layers)) return host_mlp_jet(h, layers);
  }
  for (const auto& m : net->children()) {
    if (const auto linear = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) h = ops::linear(h, linear->weight, linear->bias);
    else if (std::dynamic_pointer_cast<torch::nn::TanhImpl>(m)) h = ops::tanh(h);
    else if (std::dynamic_pointer_cast<torch::nn::ReLUImpl>(m)) h = ops::relu(h);
    else if (const auto leaky = std::dynamic_pointer_cast<torch::nn::LeakyReLUImpl>(m)) h = ops::leaky_relu(h, leaky->options.negative_slope());
    else if (std::dynamic_pointer_cast<torch::nn::SoftplusImpl>(m)) h = ops::softplus(h);
    else if (std::dynamic_pointer_cast<torch::nn::ELUImpl>(m)) h = ops::elu(h);
    else throw std::logic_error("mlp_jet: a module make_mlp does not build: " + m->name());
  }
  return h;
}

}  // namespace

at::Tensor host_or_module(torch::nn::Sequential net, const at::Tensor& x, Activation activation) {
  const MlpJetLayers layers = jet_layers(net, activation);
  return host_mlp_serves(x, layers) ? host_mlp(x, layers) : net->forward(x);
}

ActionDistribution ActorCritic::host_policy(const at::Tensor& observation) const {
  if (!host) return policy(observation);
  return actor->distribution(host_or_module(actor->net, observation, config.actor_activation));
}

at::Tensor ActorCritic::host_value(const at::Tensor& observation, const at::Tensor& previous_action) const {
  if (!host) return value(observation, previous_action);
  return host_or_module(critic->net, critic->input(observation, previous_action), config.critic_activation).squeeze(1);
}

Jet PolicyActor::physical_input_jet(const Jet& x) const {
  // Measured (athletes train, default LBPO and lbpo/cartpole): with two inputs the closed form
  // costs autograd's CPU time and half its memory; with four (CartPole's actor, its Categorical
  // jet in closed form) 1.6x its CPU time — the Hessian jets grow as K² per unit, autograd's
  // passes as K. So it serves K ≤ 2 (Pendulum, MountainCarContinuous). Beyond, and for
  // Categorical actors, the jet is forward-over-reverse on the host kernels, whose passes grow as
  // K too (host_mlp_hessian.hpp).
  if (takes_closed_form(x.inputs())) return closed_form_jet(x);
  if (auto jet = host_hessian_jet(x)) return *jet;
  return Actor::physical_input_jet(x);
}

std::optional<Jet> PolicyActor::host_hessian_jet(const Jet& x) const {
  if (!n_.config.host_kernels) return std::nullopt;
  MlpOutputMap map;
  if (n_.discrete) {
    map.kind = MlpOutputMap::Kind::expected_input;  // physical_input(spec, softmax(logits))
    map.forces = n_.spec.action_forces;
  } else {
    map.low = n_.spec.action_space.low;  // clip_to_box(mean)
    map.high = n_.spec.action_space.high;
  }
  const Jet s = n_.observe_states(x);
  const MlpJetLayers layers = jet_layers(n_.actor->net, n_.config.actor_activation);
  if (!host_mlp_hessian_serves(s, layers, map)) return std::nullopt;
  return host_mlp_hessian(s, layers, map).to(x.value.scalar_type());
}

Jet PolicyActor::mean_jet(const Jet& x) const {
  if (n_.discrete) throw std::logic_error("PolicyActor::mean_jet: a Categorical policy has no mean");
  return mlp_jet(n_.actor->net, n_.observe_states(x), n_.config.actor_activation, n_.config.host_kernels);
}

namespace {

// ops::clamp's numbers (the value min'd with high, max'd with low; the derivatives times 1 strictly
// inside, times 0 elsewhere) in one pass over host memory where no graph is recorded (planning).
Jet clip_jet_on_host(const Jet& mean, const std::vector<double>& low, const std::vector<double>& high) {
  const std::int64_t B = mean.value.size(0), A = mean.width(), D = mean.inputs(), DD = mean.hessian.defined() ? D * D : 0;
  const at::Tensor v = mean.value.contiguous(), J = mean.jacobian.contiguous();
  const at::Tensor H = mean.hessian.defined() ? mean.hessian.contiguous() : at::Tensor();
  Jet out{at::empty_like(v), at::empty_like(J), H.defined() ? at::empty_like(H) : at::Tensor()};
  const float *pv = v.data_ptr<float>(), *pJ = J.data_ptr<float>(), *pH = H.defined() ? H.data_ptr<float>() : nullptr;
  float *ov = out.value.data_ptr<float>(), *oJ = out.jacobian.data_ptr<float>(), *oH = pH ? out.hessian.data_ptr<float>() : nullptr;
  for (std::int64_t e = 0; e < B * A; ++e) {
    const float lo = static_cast<float>(low[static_cast<std::size_t>(e % A)]), hi = static_cast<float>(high[static_cast<std::size_t>(e % A)]);
    const float x = pv[e], inside = x > lo && x < hi ? 1.0f : 0.0f;
    const float below_high = std::isnan(x) || x <= hi ? x : hi;  // at::min and at::max carry NaN
    ov[e] = std::isnan(below_high) || below_high >= lo ? below_high : lo;
    for (std::int64_t k = 0; k < D; ++k) oJ[e * D + k] = pJ[e * D + k] * inside;
    for (std::int64_t k = 0; k < DD; ++k) oH[e * DD + k] = pH[e * DD + k] * inside;
  }
  return out;
}

Jet clip_jet(const ActorCritic& n, const Jet& mean, at::ScalarType dtype) {
  if (n.config.host_kernels && !mean.needs_graph() && mean.on_host_float())
    return clip_jet_on_host(mean, n.spec.action_space.low, n.spec.action_space.high).to(dtype);
  auto bound = [&](const std::vector<double>& b) { return torch::tensor(b, mean.value.options()); };
  return ops::clamp(mean, bound(n.spec.action_space.low), bound(n.spec.action_space.high)).to(dtype);
}

}  // namespace

Jet PolicyActor::closed_form_jet(const Jet& x) const {
  if (n_.discrete) throw std::logic_error("PolicyActor::closed_form_jet: a Categorical policy's jet is autograd's");
  return clip_jet(n_, mean_jet(x), x.value.scalar_type());
}

PolicyAtState::PolicyAtState(const PolicyActor& policy, const at::Tensor& x) : policy_(policy), x_(x) {
  const ActorCritic& n = policy.networks();
  if (!policy.takes_closed_form(x.size(1))) {  // no jet is made for a policy that takes none here
    distribution_ = n.host_policy(n.observe_states(x));
    return;
  }
  const Jet mean = policy.mean_jet(Jet::variable(x));
  jet_ = clip_jet(n, mean, x.scalar_type());
  distribution_ = n.actor->distribution(mean.value);
}

Jet PolicyAtState::physical_input_jet(const Jet& x) const {
  // The world model asks at its own copy of the state (in its dtype): the same numbers are x_.
  const bool at_x = jet_.value.defined() && x.value.sizes() == x_.sizes() && x.inputs() == x_.size(1) &&
                    at::equal(x.value.detach(), x_.detach().to(x.value.scalar_type()));
  return at_x ? jet_.to(x.value.scalar_type()) : policy_.physical_input_jet(x);
}

at::Tensor PolicyActor::physical_input(const at::Tensor& x) const {
  auto dist = n_.policy(n_.observe_states(x));
  at::Tensor u = n_.discrete ? athletes::physical_input(n_.spec, torch::softmax(dist.logits, 1)) : n_.clip_to_box(dist.mean);
  return u.to(x.scalar_type());
}

}  // namespace athletes
