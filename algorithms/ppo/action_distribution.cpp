#include "algorithms/ppo/action_distribution.hpp"

#include <torch/torch.h>

#include <cmath>

namespace athletes {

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

ActionDistribution ActionDistribution::detached_copy() const {
  ActionDistribution d = *this;
  if (discrete) {
    d.logits = logits.clone();
  } else {
    d.mean = mean.clone();
    d.log_std = log_std.clone();
  }
  return d;
}

ActionDistribution ActionDistribution::rows(const at::Tensor& r) const {
  ActionDistribution d = *this;
  if (discrete) {
    d.logits = logits.index_select(0, r);
  } else {
    d.mean = mean.index_select(0, r);
    d.log_std = log_std.index_select(0, r);
  }
  return d;
}

}  // namespace athletes
