#pragma once
// PPO as LBPO uses it (thesis §2.2.1, Alg. 1, 2, 8, 9): Monte-Carlo returns bootstrapped on the
// critic's scale, returns standardised over the batch, a critic that regresses them and sees the
// previous action (Eq. 3.3), advantages R̃ − v_old; GAE(λ) as an option. The update is a list of
// ActorCriticUpdater components (Proximal by default; Dreaming is added by config).
#include <ATen/core/Generator.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "algorithms/batch_size.hpp"
#include "algorithms/ppo/actor_critic_updater.hpp"
#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/numerics/activation.hpp"
#include "athletes/spec.hpp"

namespace athletes {

ATHLETES_ENUM(ReturnEstimator, monte_carlo, gae)
// The learning rates over the run (UpdateContext::progress: real steps ÷ the runner's budget),
// falling from the configured rates to lr_min_fraction of them: CleanRL's `anneal_lr` is `linear`.
ATHLETES_ENUM(LearningRateSchedule, constant, linear, cosine)

struct ActorCritic;

class PPO final : public Agent {
 public:
  struct Config {
    config::Bounded<double, 0.0, 1.0> gamma = 0.99;
    ReturnEstimator returns = ReturnEstimator::monte_carlo;
    config::Bounded<double, 0.0, 1.0> gae_lambda = 0.95;
    bool normalize_advantages = false;  // on top of the standardised returns
    // Alg. 9: the critic regresses the returns standardised over each batch; false: the raw returns
    // (Stable-Baselines3's critic), advantages on the raw scale.
    bool standardize_returns = true;
    std::vector<std::int64_t> actor_hidden{64, 64};
    std::vector<std::int64_t> critic_hidden{64, 64};
    Activation actor_activation = Activation::tanh;
    Activation critic_activation = Activation::leaky_relu;
    bool critic_uses_previous_action = true;  // Eq. 3.3
    config::Bounded<double, 0.0, 1.0> lr_actor = 5e-5;
    config::Bounded<double, 0.0, 1.0> lr_critic = 1e-3;
    config::Bounded<double, 0.0, 10.0> weight_decay = 1e-2;
    double initial_log_std = 0.0;       // Gaussian policies
    // Orthogonal initial weights (gain √2 in hidden layers, 0.01 for the policy's output, 1 for the
    // value's) and zero biases, as Stable-Baselines3 and CleanRL start; false: torch.nn.Linear's
    // default (Kaiming-uniform).
    bool orthogonal_init = false;
    LearningRateSchedule lr_schedule = LearningRateSchedule::constant;
    std::optional<std::int64_t> cosine_restart_period;  // updates per cosine cycle (warm restarts)
    config::Bounded<double, 1.0, 100.0> cosine_period_mult = 1.0;
    config::Bounded<double, 0.0, 1.0> lr_min_fraction = 0.0;  // of either schedule
    // CPU: act and run the proximal update through hand-written kernels (host_networks.hpp), 4-5x
    // faster at these sizes; false: through libtorch's autograd, the reference (other devices always).
    bool host_kernels = true;
    // (Not a braced list: GCC 12 crashes counting the fields of an aggregate with one here.)
    std::vector<Spec<ActorCriticUpdater>> updaters =
        std::vector<Spec<ActorCriticUpdater>>(1, Spec<ActorCriticUpdater>("Proximal"));

    std::optional<config::Invalid> invalid() const {
      if (cosine_restart_period && lr_schedule != LearningRateSchedule::constant)
        return config::Invalid{"lr_schedule", "constant when cosine_restart_period is set (one schedule: by updates or over the run)"};
      if (cosine_restart_period && *cosine_restart_period < 1)
        return config::Invalid{"cosine_restart_period", "a number of updates of at least 1"};
      return std::nullopt;
    }

    // The rollout length belongs to whoever collects (runner.rollout_steps; Dyna's planning:
    // num_planning_steps), so it cannot disagree with the agent's.
    static std::optional<std::string> retired(std::string_view key) {
      if (key == "rollout_steps") return "the rollout length is the collector's: set runner.rollout_steps (for Dyna's planning rollouts, num_planning_steps)";
      return std::nullopt;
    }
  };

  PPO(const Config& config, BuildContext& ctx);
  ~PPO() override;

  Decision act(const ActInput& input) override;
  at::Tensor act_deterministic(const at::Tensor& observation) override;
  const Actor* actor() const override;
  DensePolicy dense_policy() const override;
  Metrics update(const Rollout& rollout, UpdateContext& context) override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

  const Config& config() const { return config_; }

 private:
  // act() through HostNetworks (CPU, float32 observations): the same draws as the autograd path.
  bool on_host(const at::Tensor& observation) const;
  Decision act_on_host(const ActInput& input);
  at::Tensor act_deterministic_on_host(const at::Tensor& observation);
  // The rates' factor for this update (1 without a schedule), set on the optimizers.
  double apply_learning_rate_schedule(double progress);

  Config config_;
  BuildContext ctx_;
  std::unique_ptr<ActorCritic> nets_;
  std::unique_ptr<Actor> actor_;
  std::vector<std::unique_ptr<ActorCriticUpdater>> updaters_;
  at::Generator generator_;  // action sampling
  // The critic's scale (μ, σ of the returns it was last fitted to), for bootstrapping.
  double return_mean_ = 0, return_std_ = 1;
  std::int64_t updates_ = 0;
};

}  // namespace athletes
