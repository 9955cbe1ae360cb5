#pragma once
// PPO as LBPO uses it (thesis §2.2.1, Alg. 1, 2, 8, 9): Monte-Carlo returns bootstrapped on the
// critic's scale, returns standardised over the batch, a critic that regresses them and sees the
// previous action (Eq. 3.3), advantages R̃ − v_old; GAE(λ) as an option. The update is a list of
// Updater components (Proximal by default; Dreaming is added by config).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/nn/activation.hpp"
#include "athletes/spec.hpp"

namespace athletes {

ATHLETES_ENUM(ReturnEstimator, monte_carlo, gae)

/// `all` or a positive number of samples.
struct BatchSize {
  std::int64_t value = 0;  // 0: the whole batch
  static BatchSize from_node(const config::Node& n, const std::string& path);
  config::Node to_node() const;
  static std::string type_description() { return "`all` or a positive integer"; }
};

struct PpoNetworks;

class PPO final : public Agent {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 1000000> rollout_steps = 50;  // T: steps per env per update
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
    std::optional<std::int64_t> cosine_restart_period;  // updates per cosine cycle (warm restarts)
    config::Bounded<double, 1.0, 100.0> cosine_period_mult = 1.0;
    config::Bounded<double, 0.0, 1.0> lr_min_fraction = 0.0;
    // CPU: act and run the proximal update through hand-written kernels (host_networks.hpp), 4-5x
    // faster at these sizes; false: through libtorch's autograd, the reference (other devices always).
    bool host_kernels = true;
    // (Not a braced list: GCC 12 crashes counting the fields of an aggregate with one here.)
    std::vector<Spec<Updater>> updaters = std::vector<Spec<Updater>>(1, Spec<Updater>("Proximal"));
  };

  PPO(const Config& config, BuildContext& ctx);
  ~PPO() override;

  at::Tensor step(const StepResult& result) override;
  at::Tensor act(const at::Tensor& observation, bool deterministic) override;
  void begin_episodes() override;
  TensorMap episode_state() const override;
  void restore_episode(const TensorMap& state) override;
  void discard_rollout() override;
  const Actor* actor() const override;
  bool ready() const override;
  Metrics update(UpdateContext& context) override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

  const Config& config() const { return config_; }

 private:
  void compute_targets();
  // step() and act() through HostNetworks (CPU, float32 observations).
  bool can_use_host(const StepResult& result) const;
  at::Tensor step_on_host(const StepResult& result);
  at::Tensor act_on_host(const at::Tensor& observation, bool deterministic);
  void apply_learning_rate_schedule();

  Config config_;
  BuildContext ctx_;
  void ensure_rows(std::int64_t rows, std::int64_t envs);

  std::unique_ptr<PpoNetworks> nets_;
  std::unique_ptr<Actor> actor_;
  std::vector<std::unique_ptr<Updater>> updaters_;
};

}  // namespace athletes
