// The proximal update (Alg. 1 and 2): critic regression on the standardised returns, then the
// clipped surrogate with an entropy bonus and a KL(π_old ‖ π_θ) penalty and/or early stop.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <optional>

#include "algorithms/ppo/ppo_networks.hpp"
#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/registry.hpp"

namespace athletes {

class Proximal final : public Updater {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 100000> num_sgd_iters = 30;
    BatchSize batch_size;  // `all`: every iteration uses the whole batch
    // Instead of batch_size: the batch split into this many minibatches (CleanRL's setting), so an
    // imagined batch ten times the real one gets as many SGD steps as the real one, not ten times more.
    std::optional<config::Bounded<std::int64_t, 1, 1000000>> num_minibatches;
    config::Bounded<double, 0.0, 10.0> clip_eps = 0.2;
    double entropy_coef = 0.0;
    config::Bounded<double, 0.0, 1000.0> kl_coef = 0.0;
    std::optional<double> target_kl;  // stop the iterations once the KL exceeds it
    config::Bounded<double, 0.0, 1000.0> max_grad_norm = 0.5;  // 0: no clipping
    bool update_critic = true;

    std::optional<config::Invalid> invalid() const {
      if (num_minibatches && batch_size.value != 0) return config::Invalid{"num_minibatches", "give batch_size or num_minibatches, not both"};
      return std::nullopt;
    }
  };

  Proximal(const Config& config, BuildContext& ctx) : config_(config), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {}

  Metrics update(UpdateTarget& target, UpdateContext&) override {
    auto& n = dynamic_cast<PpoNetworks&>(target);
    const auto& b = n.batch;
    const std::int64_t N = b.observations.size(0);
    const std::int64_t M = config_.num_minibatches ? std::max<std::int64_t>(N / config_.num_minibatches->value, 1)
                           : config_.batch_size.value == 0 ? N
                                                           : std::min<std::int64_t>(config_.batch_size.value, N);
    double actor_loss = 0, critic_loss = 0, entropy = 0, kl = 0, clip_fraction = 0;
    std::int64_t steps = 0, iterations = 0;
    ActionDistribution old;
    {
      torch::NoGradGuard no_grad;
      old = n.policy(b.observations);
      // Own copies: views of log_std would see the optimizer's in-place steps.
      if (old.discrete) old.logits = old.logits.clone();
      else {
        old.mean = old.mean.clone();
        old.log_std = old.log_std.clone();
      }
    }
    bool stop = false;
    for (std::int64_t it = 0; it < config_.num_sgd_iters && !stop; ++it) {
      ++iterations;
      const bool whole_batch = M == N;  // then nothing is shuffled or gathered
      at::Tensor order;
      if (!whole_batch) order = torch::randperm(N, generator_, torch::TensorOptions().dtype(at::kLong)).to(b.observations.device());
      for (std::int64_t start = 0; start + M <= N; start += M) {
        auto pick = [&](const at::Tensor& x) { return whole_batch ? x : x.index_select(0, order.narrow(0, start, M)); };
        auto obs = pick(b.observations);
        if (config_.update_critic) {
          auto v = n.value(obs, pick(b.previous_actions));
          auto loss = torch::mse_loss(v, pick(b.returns));
          n.critic_optimizer->zero_grad();
          loss.backward();
          n.critic_optimizer->step(config_.max_grad_norm);
          critic_loss += loss.item<double>();
        }
        auto dist = n.policy(obs);
        auto logp = dist.log_prob(pick(b.actions));
        auto adv = pick(b.advantages);
        auto ratio = (logp - pick(b.log_probs)).exp();
        auto surrogate = torch::min(ratio * adv, ratio.clamp(1 - config_.clip_eps.value, 1 + config_.clip_eps.value) * adv);
        const ActionDistribution old_part = whole_batch ? old : slice(old, order.narrow(0, start, M));
        auto kl_terms = old_part.kl(dist);
        auto ent = dist.entropy().mean();
        auto loss = -surrogate.mean() - config_.entropy_coef * ent + config_.kl_coef.value * kl_terms.mean();
        n.actor_optimizer->zero_grad();
        loss.backward();
        n.actor_optimizer->step(config_.max_grad_norm);
        actor_loss += loss.item<double>();
        entropy += ent.item<double>();
        const double batch_kl = kl_terms.mean().item<double>();
        kl += batch_kl;
        clip_fraction += ((ratio - 1).abs() > config_.clip_eps.value).to(at::kFloat).mean().item<double>();
        ++steps;
        if (config_.target_kl && batch_kl > *config_.target_kl) {
          stop = true;
          break;
        }
      }
    }
    const double s = std::max<std::int64_t>(steps, 1);
    return {{"actor_loss", actor_loss / s}, {"critic_loss", critic_loss / s}, {"entropy", entropy / s},
            {"kl", kl / s}, {"clip_fraction", clip_fraction / s}, {"sgd_iterations", static_cast<double>(iterations)},
            {"sgd_steps", static_cast<double>(steps)}};
  }

  void save(TensorMap& out, const std::string& prefix) const override { out[prefix + "generator"] = generator_.get_state(); }
  void load(const TensorMap& in, const std::string& prefix) override { generator_.set_state(require(in, prefix + "generator")); }

 private:
  static ActionDistribution slice(const ActionDistribution& d, const at::Tensor& idx) {
    ActionDistribution s;
    s.discrete = d.discrete;
    if (d.discrete) s.logits = d.logits.index_select(0, idx);
    else {
      s.mean = d.mean.index_select(0, idx);
      s.log_std = d.log_std.index_select(0, idx);
    }
    return s;
  }

  Config config_;
  at::Generator generator_;
};

ATHLETES_REGISTER(Updater, Proximal, "Proximal");

}  // namespace athletes
