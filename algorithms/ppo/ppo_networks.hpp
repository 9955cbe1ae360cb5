#pragma once
// PPO's networks, optimizers and rollout batch: what its updaters (Proximal, Dreaming) work on.
// Included only by .cpp files of algorithms (which use the torch precompiled header).
#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include "athletes/optim/flat_adamw.hpp"
#include "algorithms/ppo/host_networks.hpp"
#include "algorithms/ppo/ppo.hpp"
#include "athletes/environment.hpp"
#include "athletes/updater.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

/// A policy's action distribution for a batch: diagonal Gaussian or Categorical.
struct ActionDistribution {
  bool discrete = false;
  at::Tensor mean, log_std;  // Gaussian [B, A]
  at::Tensor logits;         // Categorical [B, n]

  at::Tensor sample(at::Generator& gen) const;  // no gradient
  at::Tensor rsample(const at::Tensor& noise) const;  // reparameterised (Gaussian)
  /// Categorical: a straight-through Gumbel-softmax sample [B, n], exactly one-hot in the
  /// forward pass with the relaxed sample's gradient (the dreaming update's differentiable path).
  at::Tensor rsample_straight_through(at::Generator& gen, double temperature = 1.0) const;
  at::Tensor mode() const;
  at::Tensor log_prob(const at::Tensor& action) const;  // [B]
  at::Tensor entropy() const;                           // [B]
  /// KL(this ‖ other) per sample, [B].
  at::Tensor kl(const ActionDistribution& other) const;
};

struct RolloutBatch {
  at::Tensor observations;      // [N, obs]
  at::Tensor states;            // [N, 2N'] generalised states (physical environments), else undefined
  at::Tensor actions;           // [N] int64 or [N, A]
  at::Tensor previous_actions;  // [N, A'] encoded for the critic (one-hot for discrete)
  at::Tensor log_probs;         // [N] behaviour policy
  at::Tensor advantages;        // [N]
  at::Tensor returns;           // [N] standardised returns R̃ (the critic's target)
  at::Tensor values;            // [N] v_old
};

struct PpoNetworks : UpdateTarget {
  PpoNetworks(const PPO::Config& config, const EnvironmentSpec& spec, c10::Device device, std::uint64_t seed,
              std::shared_ptr<const Physics> physics);

  ActionDistribution policy(const at::Tensor& observation) const;
  /// v(o, a_prev) on the standardised scale [B].
  at::Tensor value(const at::Tensor& observation, const at::Tensor& previous_action) const;
  /// The critic's encoding of an action: one-hot for discrete, the value itself for continuous.
  at::Tensor encode_action(const at::Tensor& action) const;
  /// Clips Gaussian actions into the action space before they reach the environment.
  at::Tensor to_environment(const at::Tensor& action) const;

  PPO::Config config;
  EnvironmentSpec spec;
  std::shared_ptr<const Physics> physics;  // observations of imagined states (dreaming)
  c10::Device device;
  bool discrete;
  std::int64_t action_dim;    // A (Box) or n (Discrete)
  mutable torch::nn::Sequential actor{nullptr};  // mutable: forward() is not const in libtorch
  mutable torch::nn::Sequential critic{nullptr};
  torch::Tensor log_std;
  std::unique_ptr<FlatAdamW> actor_optimizer;
  std::unique_ptr<FlatAdamW> critic_optimizer;
  at::Generator generator;  // action sampling
  std::unique_ptr<HostNetworks> host;  // set on CPU unless config.host_kernels is false

  // Rollout storage, T x B.
  std::int64_t t = 0;  // rows complete
  // Rows grow as needed (planning rollouts are longer than real ones) and follow the number of
  // environments stepped (a surrogate may run another batch size).
  at::Tensor obs, act, prev_act, logp, val, rew, term, trunc, boot_value, states;
  // The step in flight: chosen for the latest observation, its reply not yet seen.
  bool has_pending = false;
  at::Tensor pending_obs, pending_act, pending_prev, pending_logp, pending_val, pending_state;
  at::Tensor last_action;  // a_{t-1} per env (zeros after an episode ends)
  // The critic's scale (μ, σ of the returns it was last fitted to), for bootstrapping.
  double return_mean = 0, return_std = 1;
  std::int64_t updates = 0;
  RolloutBatch batch;
};

/// The observation networks see of generalised states x (the environment's layout), float32.
at::Tensor observe_states(const PpoNetworks& n, const at::Tensor& x);
/// Gaussian actions clipped into the Box, differentiably (as the environment clips them).
at::Tensor clip_to_box(const PpoNetworks& n, const at::Tensor& action);

/// The policy as world models see it: u(x) = the physical input of the policy's action for the
/// observation of x. Gaussian: the mean, clipped to the Box; Categorical: the expected input
/// under the action probabilities (a differentiable stand-in for the sampled one).
class PolicyActor final : public Actor {
 public:
  explicit PolicyActor(const PpoNetworks& n) : n_(n) {}
  at::Tensor physical_input(const at::Tensor& x) const override;

 private:
  const PpoNetworks& n_;
};

torch::nn::Sequential make_mlp(std::int64_t in, const std::vector<std::int64_t>& hidden, std::int64_t out,
                               Activation activation);

}  // namespace athletes
