// A small agent in the style of the thesis's Listing B.2: linear actor and critic, one AdamW
// optimizer, Monte-Carlo returns and the clipped surrogate. Registered from a plugin.
#include <athletes/agent.hpp>
#include <athletes/build_context.hpp>
#include <athletes/environment.hpp>
#include <athletes/registry.hpp>
#include <torch/torch.h>

namespace {

class SimplePPO final : public athletes::Agent {
 public:
  struct Config {
    double gamma = 0.99;
    std::int64_t num_iters = 30;
    double lr = 1e-3;
    std::int64_t rollout_steps = 64;
    double clip_eps = 0.2;
  };

  SimplePPO(const Config& c, athletes::BuildContext& ctx) : config_(c), spec_(*ctx.env) {
    discrete_ = spec_.action_space.is_discrete();
    const auto obs = spec_.observation_space.flat_size();
    a_dim_ = discrete_ ? spec_.action_space.n : spec_.action_space.flat_size();
    actor_ = torch::nn::Linear(obs, a_dim_);
    critic_ = torch::nn::Linear(obs, 1);
    log_std_ = torch::zeros({a_dim_}).requires_grad_(!discrete_);
    std::vector<torch::Tensor> params = actor_->parameters();
    for (auto& p : critic_->parameters()) params.push_back(p);
    if (!discrete_) params.push_back(log_std_);
    optimizer_ = std::make_unique<torch::optim::AdamW>(params, torch::optim::AdamWOptions(c.lr));
  }

  // Make the distribution and use it for the extra outputs: action, value, log-prob.
  std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> forward(const torch::Tensor& obs, torch::Tensor action = {}) {
    auto out = actor_->forward(obs);
    torch::Tensor logp;
    if (discrete_) {
      auto lp = torch::log_softmax(out, 1);
      if (!action.defined()) action = torch::multinomial(lp.exp(), 1).squeeze(1);
      logp = lp.gather(1, action.unsqueeze(1)).squeeze(1);
    } else {
      if (!action.defined()) action = (out + log_std_.exp() * torch::randn_like(out)).detach();
      logp = (-0.5 * ((action - out) / log_std_.exp()).pow(2) - log_std_ - 0.9189385332).sum(1);
    }
    return {action, critic_->forward(obs).squeeze(1), logp};
  }

  // Store the environment's reply in the buffer and return the next action.
  at::Tensor step(const athletes::StepResult& r) override {
    torch::NoGradGuard no_grad;
    if (pending_) {
      rewards_.push_back(r.reward.to(torch::kFloat));
      dones_.push_back(r.terminated.logical_or(r.truncated).to(torch::kFloat));
    }
    auto [action, value, logp] = forward(r.observation);
    obs_.push_back(r.observation.clone());
    actions_.push_back(action);
    logps_.push_back(logp);
    pending_ = true;
    return discrete_ ? action : action.clamp(spec_.action_space.low[0], spec_.action_space.high[0]);
  }

  at::Tensor act(const at::Tensor& obs, bool deterministic) override {
    torch::NoGradGuard no_grad;
    auto out = actor_->forward(obs);
    if (discrete_) return deterministic ? out.argmax(1) : std::get<0>(forward(obs));
    return (deterministic ? out : std::get<0>(forward(obs))).clamp(spec_.action_space.low[0], spec_.action_space.high[0]);
  }

  bool ready() const override { return static_cast<std::int64_t>(rewards_.size()) >= config_.rollout_steps; }

  athletes::Metrics update(athletes::UpdateContext&) override {
    const auto T = static_cast<std::int64_t>(rewards_.size());
    torch::Tensor ret;
    {
      torch::NoGradGuard no_grad;
      ret = std::get<1>(forward(obs_[T]));  // bootstrap at the end of the buffer
    }
    std::vector<torch::Tensor> returns(T);
    for (std::int64_t t = T - 1; t >= 0; --t) returns[t] = ret = rewards_[t] + config_.gamma * (1 - dones_[t]) * ret;
    auto obs = torch::cat(std::vector<torch::Tensor>(obs_.begin(), obs_.begin() + T));
    auto act = torch::cat(std::vector<torch::Tensor>(actions_.begin(), actions_.begin() + T));
    auto old_logp = torch::cat(std::vector<torch::Tensor>(logps_.begin(), logps_.begin() + T));
    auto R = torch::cat(returns);
    double last = 0;
    for (std::int64_t i = 0; i < config_.num_iters; ++i) {
      auto [a, v, logp] = forward(obs, act);
      auto adv = (R - v).detach();
      adv = (adv - adv.mean()) / (adv.std() + 1e-8);
      auto ratio = (logp - old_logp).exp();
      auto loss = -torch::min(ratio * adv, ratio.clamp(1 - config_.clip_eps, 1 + config_.clip_eps) * adv).mean() +
                  0.5 * (v - R).pow(2).mean();
      optimizer_->zero_grad();
      loss.backward();
      optimizer_->step();
      last = loss.item<double>();
    }
    // Keep the pending step (its reply has not arrived) for the next buffer.
    obs_ = {obs_.back()};
    actions_ = {actions_.back()};
    logps_ = {logps_.back()};
    rewards_.clear();
    dones_.clear();
    return {{"loss", last}};
  }

  void save(athletes::TensorMap& out, const std::string& prefix) const override {
    for (const auto& p : actor_->named_parameters()) out[prefix + "actor." + p.key()] = p.value().detach().clone();
    for (const auto& p : critic_->named_parameters()) out[prefix + "critic." + p.key()] = p.value().detach().clone();
  }
  void load(const athletes::TensorMap& in, const std::string& prefix) override {
    torch::NoGradGuard no_grad;
    for (auto& p : actor_->named_parameters()) p.value().copy_(athletes::require(in, prefix + "actor." + p.key()));
    for (auto& p : critic_->named_parameters()) p.value().copy_(athletes::require(in, prefix + "critic." + p.key()));
  }

 private:
  Config config_;
  athletes::EnvironmentSpec spec_;
  bool discrete_ = false;
  std::int64_t a_dim_ = 0;
  torch::nn::Linear actor_{nullptr}, critic_{nullptr};
  torch::Tensor log_std_;
  std::unique_ptr<torch::optim::AdamW> optimizer_;
  std::vector<torch::Tensor> obs_, actions_, logps_, rewards_, dones_;
  bool pending_ = false;
};

}  // namespace

ATHLETES_REGISTER(Agent, SimplePPO, "SimplePPO");
