#pragma once
// Soft Actor-Critic as a registered Agent (algorithms/sac/sac.cpp has the algorithm's box). This
// header is the class for the files that implement it (sac.cpp, sac_dreaming.cpp).
#include <ATen/core/Generator.h>
#include <torch/nn/modules/container/sequential.h>

#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "algorithms/dreaming/dreaming.hpp"
#include "algorithms/sac/replay_buffer.hpp"
#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/numerics/activation.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

class FlatAdamW;
class HostSacStep;
struct ActionDistribution;

// The policy as a world model sees it (a full-mode LNNc evaluates it inside its Lagrangian): the
// squashed mean's action in the box at the generalised state x, differentiable in x and the
// actor's parameters (through libtorch's modules: the model's jets differentiate it twice).
class SquashedMeanActor final : public Actor {
 public:
  using Policy = std::function<at::Tensor(const at::Tensor&)>;
  explicit SquashedMeanActor(Policy policy) : policy_(std::move(policy)) {}
  at::Tensor physical_input(const at::Tensor& x) const override { return policy_(x).to(x.scalar_type()); }

 private:
  Policy policy_;
};

class SAC final : public Agent {
 public:
  struct Config {
    config::Bounded<double, 0.0, 1.0> gamma = 0.99;
    config::Bounded<double, 0.0, 1.0> tau = 0.005;  // Polyak rate of the target critics
    config::Bounded<double, 0.0, 1.0> lr = 3e-4;    // actor, critics and temperature (SB3's one rate)
    config::Bounded<std::int64_t, 1, 100000000> buffer_size = 1000000;
    config::Bounded<std::int64_t, 1, 1000000> batch_size = 256;
    config::Bounded<std::int64_t, 0, 1000000000> learning_starts = 100;  // real steps of uniform actions first
    // Per update (every train_freq steps of the runner): −1 one per real transition collected.
    config::Bounded<std::int64_t, -1, 1000000> gradient_steps = -1;
    config::Bounded<std::int64_t, 1, 1000000> target_update_interval = 1;
    std::vector<std::int64_t> actor_hidden{256, 256};
    std::vector<std::int64_t> critic_hidden{256, 256};
    Activation activation = Activation::relu;
    // The temperature α: learned from this start value towards the target entropy, or fixed.
    config::Bounded<double, 0.0, 1e6> initial_alpha = 1.0;
    bool learn_alpha = true;
    std::optional<double> target_entropy;  // unset: −|A|
    // MBPO: imagined transitions are kept apart (the newest model_buffer_size), and this share of
    // every batch comes from real data once there are imagined ones (MBPO's 0.05).
    config::Bounded<std::int64_t, 1, 100000000> model_buffer_size = 400000;
    config::Bounded<double, 0.0, 1.0> real_ratio = 1.0;
    // CPU float32: each gradient step on host memory with its gradients written out by hand over
    // HostMlp's passes (host_sac_step.hpp; tested equal to the modules'), and the policy's
    // actions through HostMlp; false: through libtorch's modules and autograd.
    bool host_kernels = true;
    // LBPO over SAC: the dreaming update's settings (unset: none), run every this many gradient
    // steps (at most once an update).
    std::optional<DreamingConfig> dreaming;
    config::Bounded<std::int64_t, 1, 100000000> dreaming_every = 250;
  };

  SAC(const Config& c, BuildContext& ctx);
  ~SAC() override;

  const Actor* actor() const override { return actor_at_state_.get(); }
  Decision act(const ActInput& input) override;
  at::Tensor act_deterministic(const at::Tensor& observation) override;
  Metrics update(const Rollout& rollout, UpdateContext& context) override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

 private:
  struct Losses {
    double actor, critic, alpha, entropy;
  };
  class Dreams;  // what dreaming sees of SAC (sac_dreaming.cpp)

  ActionDistribution gaussian(const at::Tensor& observation) const;
  std::pair<at::Tensor, at::Tensor> squashed(const at::Tensor& observation, bool deterministic);
  ReplayBatch batch() { return batch(config_.batch_size, true); }
  ReplayBatch batch(std::int64_t n, bool imagined_too);
  ReplayBatch on_device(const ReplayBatch& b) const;
  at::Tensor forward(torch::nn::Sequential net, const at::Tensor& x) const;
  at::Tensor q(const torch::nn::Sequential& net, const at::Tensor& o, const at::Tensor& a) const;
  double alpha() const;
  Losses gradient_step(const ReplayBatch& b);
  Losses autograd_step(const ReplayBatch& b);
  Losses host_step(const ReplayBatch& b);
  at::Tensor observe(const at::Tensor& x) const;
  at::Tensor mean_action_at_state(const at::Tensor& x) const;
  at::Tensor to_box(const at::Tensor& squashed_action) const { return low_ + (squashed_action + 1) * 0.5 * (high_ - low_); }
  Metrics dream(const UpdateContext& context);

  Config config_;
  BuildContext ctx_;
  at::Generator generator_;
  std::int64_t obs_ = 0, act_ = 0;
  at::Tensor low_, high_, log_alpha_;
  at::Tensor critics_flat_, targets_flat_;  // the critics' and the targets' parameters, flat, same order
  double target_entropy_ = 0;
  torch::nn::Sequential actor_{nullptr}, q1_{nullptr}, q2_{nullptr}, q1_target_{nullptr}, q2_target_{nullptr};
  std::unique_ptr<FlatAdamW> actor_optimizer_, critic_optimizer_, alpha_optimizer_;
  std::unique_ptr<ReplayBuffer> buffer_, model_buffer_;  // model_buffer_: with real_ratio < 1 only
  std::unique_ptr<SquashedMeanActor> actor_at_state_;
  std::unique_ptr<Dreamer> dreamer_;  // with `dreaming` only
  std::unique_ptr<HostSacStep> host_step_;  // with host_kernels on CPU float32 parameters
  std::int64_t real_steps_ = 0;       // real transitions stored (all sub-environments): the warm-up's clock
  std::int64_t gradient_steps_ = 0;   // for target_update_interval and dreaming_every
};

}  // namespace athletes
