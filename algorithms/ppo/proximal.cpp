// The proximal update (Alg. 1 and 2): critic regression on the standardised returns, then the
// clipped surrogate with an entropy bonus and a KL(π_old ‖ π_θ) penalty and/or early stop.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <optional>

#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/ppo/actor_critic_updater.hpp"
#include "athletes/build_context.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/registry.hpp"

namespace athletes {

class Proximal final : public ActorCriticUpdater {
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
    // false: the critic's step only -- the actor then learns from another updater alone (Fig. 4.1's
    // dreaming-only arm: the proximal actor step off, the critic still fitted to the returns).
    bool update_actor = true;
    std::string metrics_prefix = "";  // its metrics unprefixed: actor_loss, critic_loss, ...

    std::optional<config::Invalid> invalid() const {
      if (num_minibatches && batch_size.value != 0) return config::Invalid{"num_minibatches", "give batch_size or num_minibatches, not both"};
      if (!update_actor && !update_critic) return config::Invalid{"update_actor", "an updater that updates neither the actor nor the critic"};
      return std::nullopt;
    }
  };

  Proximal(const Config& config, BuildContext& ctx) : config_(config), generator_(at::make_generator<at::CPUGeneratorImpl>(ctx.seed)) {}

  Metrics update(ActorCritic& n, const RolloutBatch& batch, UpdateContext&) override {
    if (n.host) {
      HostSteps steps(n, batch, host_buffers_);
      return iterate(batch, steps);
    }
    AutogradSteps steps(n, batch);
    return iterate(batch, steps);
  }
  const std::string& metrics_prefix() const override { return config_.metrics_prefix; }

  void save(TensorMap& out, const std::string& prefix) const override { out[prefix + "generator"] = generator_.get_state(); }
  void load(const TensorMap& in, const std::string& prefix) override { generator_.set_state(require(in, prefix + "generator")); }

 private:
  using Surrogate = HostNetworks::Surrogate;

  // Alg. 2's loop, the same for both ways of computing a step: num_sgd_iters passes over the
  // batch in shuffled minibatches, the critic's step then the actor's, stopping early once the
  // KL exceeds target_kl.
  template <class Steps>
  Metrics iterate(const RolloutBatch& batch, Steps& steps) {
    const std::int64_t N = batch.observations.size(0);
    const std::int64_t M = config_.num_minibatches ? std::max<std::int64_t>(N / config_.num_minibatches->value, 1)
                           : config_.batch_size.value == 0 ? N
                                                           : std::min<std::int64_t>(config_.batch_size.value, N);
    double actor_loss = 0, critic_loss = 0, entropy = 0, kl = 0, clip_fraction = 0;
    std::int64_t count = 0, iterations = 0;
    bool stop = false;
    for (std::int64_t it = 0; it < config_.num_sgd_iters && !stop; ++it) {
      throw_if_interrupted();
      ++iterations;
      const bool whole_batch = M == N;  // then nothing is shuffled or gathered
      at::Tensor order;
      if (!whole_batch) order = torch::randperm(N, generator_, torch::TensorOptions().dtype(at::kLong));
      for (std::int64_t start = 0; start + M <= N; start += M) {
        steps.select(whole_batch ? at::Tensor() : order.narrow(0, start, M));
        if (config_.update_critic) critic_loss += steps.critic(config_.max_grad_norm);
        ++count;
        if (!config_.update_actor) continue;
        const Surrogate s = steps.actor(config_.clip_eps, config_.entropy_coef, config_.kl_coef, config_.max_grad_norm);
        actor_loss += s.loss;
        entropy += s.entropy;
        kl += s.kl;
        clip_fraction += s.clip_fraction;
        if (config_.target_kl && s.kl > *config_.target_kl) {
          stop = true;
          break;
        }
      }
    }
    const double c = std::max<std::int64_t>(count, 1);
    return {{"actor_loss", actor_loss / c}, {"critic_loss", critic_loss / c}, {"entropy", entropy / c},
            {"kl", kl / c}, {"clip_fraction", clip_fraction / c}, {"sgd_iterations", static_cast<double>(iterations)},
            {"sgd_steps", static_cast<double>(count)}};
  }

  // A step through libtorch's autograd: any device, the reference for HostSteps.
  struct AutogradSteps {
    ActorCritic& n;
    const RolloutBatch& b;
    ActionDistribution old;  // π_old on the whole batch
    at::Tensor rows;         // the minibatch's rows (undefined: all)

    AutogradSteps(ActorCritic& networks, const RolloutBatch& batch) : n(networks), b(batch) {
      torch::NoGradGuard no_grad;
      old = n.policy(b.observations).detached_copy();
    }
    void select(const at::Tensor& picked) { rows = picked.defined() ? picked.to(b.observations.device()) : picked; }
    at::Tensor pick(const at::Tensor& x) const { return rows.defined() ? x.index_select(0, rows) : x; }

    double critic(double max_grad_norm) {
      auto v = n.value(pick(b.observations), pick(b.previous_actions));
      auto loss = torch::mse_loss(v, pick(b.returns));
      n.critic_optimizer->zero_grad();
      loss.backward();
      n.critic_optimizer->step(max_grad_norm);
      return loss.item<double>();
    }

    Surrogate actor(double clip_eps, double entropy_coef, double kl_coef, double max_grad_norm) {
      auto dist = n.policy(pick(b.observations));
      auto logp = dist.log_prob(pick(b.actions));
      auto adv = pick(b.advantages);
      auto ratio = (logp - pick(b.log_probs)).exp();
      auto surrogate = torch::min(ratio * adv, ratio.clamp(1 - clip_eps, 1 + clip_eps) * adv);
      const ActionDistribution old_part = rows.defined() ? old.rows(rows) : old;
      auto kl_terms = old_part.kl(dist);
      auto ent = dist.entropy().mean();
      auto loss = -surrogate.mean() - entropy_coef * ent + kl_coef * kl_terms.mean();
      n.actor_optimizer->zero_grad();
      loss.backward();
      n.actor_optimizer->step(max_grad_norm);
      Surrogate s;
      s.loss = loss.item<double>();
      s.entropy = ent.item<double>();
      s.kl = kl_terms.mean().item<double>();
      s.clip_fraction = ((ratio - 1).abs() > clip_eps).to(at::kFloat).mean().item<double>();
      return s;
    }
  };

  // Host memory reused across updates: the minibatch's rows, gathered, and π_old.
  struct HostBuffers {
    std::vector<float> observations, previous_actions, returns, continuous_actions, log_probs, advantages, old_policy,
        old_policy_rows, old_log_std;
    std::vector<std::int64_t> discrete_actions;
  };

  // A step through HostNetworks' hand-written kernels (CPU).
  struct HostSteps {
    ActorCritic& n;
    HostBuffers& buf;
    std::int64_t N, O, A, P;  // rows, observation width, action width, critic's action width
    const float *obs, *prev, *returns, *continuous, *logp, *adv;
    const std::int64_t* discrete;
    HostNetworks::Minibatch mb;
    const float* mb_prev = nullptr;
    const float* mb_returns = nullptr;

    HostSteps(ActorCritic& networks, const RolloutBatch& b, HostBuffers& buffers) : n(networks), buf(buffers) {
      N = b.observations.size(0);
      O = b.observations.size(1);
      A = n.action_dim;
      P = b.previous_actions.size(1);
      obs = b.observations.data_ptr<float>();
      prev = b.previous_actions.data_ptr<float>();
      returns = b.returns.data_ptr<float>();
      logp = b.log_probs.data_ptr<float>();
      adv = b.advantages.data_ptr<float>();
      discrete = n.discrete ? b.actions.data_ptr<std::int64_t>() : nullptr;
      continuous = n.discrete ? nullptr : b.actions.data_ptr<float>();
      // π_old on the whole batch: log-probabilities (Categorical) or means (Gaussian).
      const float* out = n.host->policy(obs, N);
      buf.old_policy.resize(static_cast<std::size_t>(N * A));
      if (n.discrete) log_softmax_rows(out, N, A, buf.old_policy.data());
      else {
        std::copy(out, out + N * A, buf.old_policy.begin());
        buf.old_log_std.assign(n.host->log_std(), n.host->log_std() + A);
      }
    }

    template <class T>
    static const T* gather(const T* from, std::int64_t width, const std::int64_t* rows, std::int64_t count, std::vector<T>& to) {
      to.resize(static_cast<std::size_t>(count * width));
      for (std::int64_t i = 0; i < count; ++i) std::copy(from + rows[i] * width, from + (rows[i] + 1) * width, to.data() + i * width);
      return to.data();
    }

    void select(const at::Tensor& picked) {
      mb.old_log_std = n.discrete ? nullptr : buf.old_log_std.data();
      if (!picked.defined()) {
        mb.rows = N;
        mb.observations = obs;
        mb.discrete_actions = discrete;
        mb.continuous_actions = continuous;
        mb.old_log_probs = logp;
        mb.advantages = adv;
        mb.old_policy = buf.old_policy.data();
        mb_prev = prev;
        mb_returns = returns;
        return;
      }
      const auto picked_rows = picked.contiguous();
      const std::int64_t* r = picked_rows.data_ptr<std::int64_t>();
      const std::int64_t M = picked_rows.numel();
      mb.rows = M;
      mb.observations = gather(obs, O, r, M, buf.observations);
      mb.discrete_actions = discrete ? gather(discrete, 1, r, M, buf.discrete_actions) : nullptr;
      mb.continuous_actions = continuous ? gather(continuous, A, r, M, buf.continuous_actions) : nullptr;
      mb.old_log_probs = gather(logp, 1, r, M, buf.log_probs);
      mb.advantages = gather(adv, 1, r, M, buf.advantages);
      mb.old_policy = gather(static_cast<const float*>(buf.old_policy.data()), A, r, M, buf.old_policy_rows);
      mb_prev = gather(prev, P, r, M, buf.previous_actions);
      mb_returns = gather(returns, 1, r, M, buf.returns);
    }

    double critic(double max_grad_norm) { return n.host->critic_step(mb.observations, mb_prev, mb_returns, mb.rows, max_grad_norm); }

    Surrogate actor(double clip_eps, double entropy_coef, double kl_coef, double max_grad_norm) {
      return n.host->actor_step(mb, clip_eps, entropy_coef, kl_coef, max_grad_norm);
    }
  };

  Config config_;
  at::Generator generator_;
  HostBuffers host_buffers_;
};

ATHLETES_REGISTER(ActorCriticUpdater, Proximal, "Proximal");

}  // namespace athletes
