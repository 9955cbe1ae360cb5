// A small agent in the style of the thesis's Listing B.2: linear actor and critic, one AdamW
// optimizer, Monte-Carlo returns and the clipped surrogate. Registered from a plugin. The runner
// owns the rollout: the agent only acts and learns from it.
#include <athletes/agent.hpp>
#include <athletes/build_context.hpp>
#include <athletes/environment.hpp>
#include <athletes/nn/module_state.hpp>
#include <athletes/registry.hpp>
#include <athletes/rollout.hpp>
#include <torch/torch.h>

namespace {

class SimplePPO final : public athletes::Agent {
 public:
  struct Config {
    double gamma = 0.99;
    std::int64_t num_iters = 30;
    double lr = 1e-3;
    double clip_eps = 0.2;
  };

  SimplePPO(const Config& c, athletes::BuildContext& ctx) : config_(c), space_(ctx.env->action_space) {
    const auto obs = ctx.env->observation_space.flat_size();
    actor_ = net_->register_module("actor", torch::nn::Linear(obs, space_.is_discrete() ? space_.n : space_.flat_size()));
    critic_ = net_->register_module("critic", torch::nn::Linear(obs, 1));
    log_std_ = net_->register_parameter("log_std", torch::zeros({space_.flat_size()}), !space_.is_discrete());
    optimizer_ = std::make_unique<torch::optim::AdamW>(net_->parameters(), torch::optim::AdamWOptions(c.lr));
  }

  // log π(a|o) of the given actions, or of fresh samples (returned in `action`).
  torch::Tensor log_prob(const torch::Tensor& obs, torch::Tensor& action) {
    auto out = actor_->forward(obs);
    if (space_.is_discrete()) {
      auto lp = torch::log_softmax(out, 1);
      if (!action.defined()) action = torch::multinomial(lp.exp(), 1).squeeze(1);
      return lp.gather(1, action.unsqueeze(1)).squeeze(1);
    }
    if (!action.defined()) action = (out + log_std_.exp() * torch::randn_like(out)).detach();
    return (-0.5 * ((action - out) / log_std_.exp()).pow(2) - log_std_ - 0.9189385332).sum(1);
  }

  athletes::Decision act(const athletes::ActInput& in) override {
    athletes::Decision d;
    d.log_prob = log_prob(in.observation, d.sample);
    d.value = critic_->forward(in.observation).squeeze(1);
    d.action = space_.is_discrete() ? d.sample : d.sample.clamp(space_.low[0], space_.high[0]);
    return d;
  }

  at::Tensor act_deterministic(const at::Tensor& obs) override {
    torch::NoGradGuard no_grad;
    auto out = actor_->forward(obs);
    return space_.is_discrete() ? out.argmax(1) : out.clamp(space_.low[0], space_.high[0]);
  }

  athletes::Metrics update(const athletes::Rollout& r, athletes::UpdateContext&) override {
    const auto T = r.size();
    auto rows = [&](const torch::Tensor& x) { return x.narrow(0, 0, T).flatten(0, 1); };
    auto done = (r.terminated.logical_or(r.truncated)).to(torch::kFloat);
    std::vector<torch::Tensor> returns(T);
    torch::Tensor ret = r.pending_value;  // bootstrap at the end of the rollout
    for (std::int64_t t = T - 1; t >= 0; --t) returns[t] = ret = r.rewards[t].to(torch::kFloat) + config_.gamma * (1 - done[t]) * ret;
    auto obs = rows(r.observations), old_logp = rows(r.log_probs), R = torch::cat(returns);
    torch::Tensor act = rows(r.actions);
    double last = 0;
    for (std::int64_t i = 0; i < config_.num_iters; ++i) {
      auto logp = log_prob(obs, act);
      auto v = critic_->forward(obs).squeeze(1);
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
    return {{"loss", last}};
  }

  void save(athletes::TensorMap& out, const std::string& prefix) const override { athletes::save_module(*net_, out, prefix); }
  void load(const athletes::TensorMap& in, const std::string& prefix) override { athletes::load_module(*net_, in, prefix); }

 private:
  Config config_;
  athletes::Space space_;
  std::shared_ptr<torch::nn::Module> net_ = std::make_shared<torch::nn::Module>();
  torch::nn::Linear actor_{nullptr}, critic_{nullptr};
  torch::Tensor log_std_;
  std::unique_ptr<torch::optim::AdamW> optimizer_;
};

}  // namespace

ATHLETES_REGISTER(Agent, SimplePPO, "SimplePPO");
