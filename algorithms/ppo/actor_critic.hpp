#pragma once
// PPO's networks and their optimizers: what its updaters (Proximal, Dreaming) update.
// Included only by .cpp files of algorithms (which use the torch precompiled header).
#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/pimpl.h>

#include <optional>

#include "algorithms/ppo/action_distribution.hpp"
#include "algorithms/ppo/host_networks.hpp"
#include "algorithms/ppo/ppo.hpp"
#include "athletes/environment.hpp"
#include "athletes/optim/flat_adamw.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

torch::nn::Sequential make_mlp(std::int64_t in, const std::vector<std::int64_t>& hidden, std::int64_t out,
                               Activation activation);
/// A make_mlp network at x on HostMlp where it serves (CPU float32: host_mlp_function.hpp, an
/// autograd function of x and the parameters), else the module's forward.
at::Tensor host_or_module(torch::nn::Sequential net, const at::Tensor& x, Activation activation);

/// π(a | o): an MLP giving logits (Categorical) or means (Gaussian, with a learned log σ per
/// action dimension, independent of the observation).
struct PolicyImpl : torch::nn::Module {
  PolicyImpl(std::int64_t observations, const std::vector<std::int64_t>& hidden, const Space& action_space,
             Activation activation, double initial_log_std);
  ActionDistribution forward(const at::Tensor& observation);
  /// The distribution of the network's output `out` (logits, or means with log σ).
  ActionDistribution distribution(const at::Tensor& out) const;
  /// The parameters in the order the flat optimizer (and HostNetworks) lays them out: the
  /// layers, then log σ.
  std::vector<at::Tensor> flat_parameters() const;

  torch::nn::Sequential net{nullptr};
  at::Tensor log_std;  // Gaussian [A]; undefined for Categorical
};
TORCH_MODULE(Policy);

/// v(o, a_prev) on the critic's scale (standardised returns by default); the previous action
/// (encoded) is an input when configured so (Eq. 3.3).
struct CriticImpl : torch::nn::Module {
  CriticImpl(std::int64_t observations, std::int64_t action_width, const std::vector<std::int64_t>& hidden,
             Activation activation, bool uses_previous_action);
  at::Tensor forward(const at::Tensor& observation, const at::Tensor& previous_action);
  /// The network's input: the observation, and the encoded previous action when it is one.
  at::Tensor input(const at::Tensor& observation, const at::Tensor& previous_action) const;

  torch::nn::Sequential net{nullptr};
  bool uses_previous_action;
};
TORCH_MODULE(Critic);

struct ActorCritic {
  ActorCritic(const PPO::Config& config, const EnvironmentSpec& spec, c10::Device device, std::shared_ptr<const Physics> physics);

  ActionDistribution policy(const at::Tensor& observation) const { return actor->forward(observation); }
  at::Tensor value(const at::Tensor& observation, const at::Tensor& previous_action) const {
    return critic->forward(observation, previous_action);
  }
  /// policy() and value() with the networks on HostMlp as autograd functions of the input and the
  /// parameters, where the host kernels serve them (`host_kernels`, CPU float32); the modules
  /// otherwise. Dreaming's imagined rollouts run these (1,024 rows, backward to actor and state).
  ActionDistribution host_policy(const at::Tensor& observation) const;
  at::Tensor host_value(const at::Tensor& observation, const at::Tensor& previous_action) const;
  /// The critic's encoding of an action: one-hot for discrete, the value itself for continuous.
  at::Tensor encode_action(const at::Tensor& action) const;
  /// Clips Gaussian actions into the action space before they reach the environment.
  at::Tensor to_environment(const at::Tensor& action) const;
  /// Gaussian actions clipped into the Box, differentiably (as the environment clips them).
  at::Tensor clip_to_box(const at::Tensor& action) const;
  /// The observation networks see of generalised states x (the environment's layout), in the networks' dtype.
  at::Tensor observe_states(const at::Tensor& x) const;
  /// The same for the jet of x (full-mode world models differentiate the policy in x).
  Jet observe_states(const Jet& x) const;

  PPO::Config config;
  EnvironmentSpec spec;
  std::shared_ptr<const Physics> physics;  // observations of imagined states (dreaming)
  c10::Device device;
  bool discrete;
  std::int64_t action_dim;  // A (Box) or n (Discrete)
  // mutable: forward() is not const in libtorch.
  mutable Policy actor{nullptr};
  mutable Critic critic{nullptr};
  std::unique_ptr<FlatAdamW> actor_optimizer;
  std::unique_ptr<FlatAdamW> critic_optimizer;
  std::unique_ptr<HostNetworks> host;  // set on CPU unless config.host_kernels is false
};

/// The policy as world models see it: u(x) = the physical input of the policy's action for the
/// observation of x. Gaussian: the mean, clipped to the Box; Categorical: the expected input
/// under the action probabilities (a differentiable stand-in for the sampled one).
class PolicyActor final : public Actor {
 public:
  explicit PolicyActor(const ActorCritic& n) : n_(n) {}
  at::Tensor physical_input(const at::Tensor& x) const override;
  /// closed_form_jet() where it is the faster (a Gaussian policy, at most two inputs), else
  /// host_hessian_jet() where it serves, else the default (autograd's derivatives).
  Jet physical_input_jet(const Jet& x) const override;
  /// Gaussian: the jet propagated through the observation and the policy's layers in closed form
  /// (one forward pass of jet ops, whose backward is first order), then through the clip.
  Jet closed_form_jet(const Jet& x) const;
  /// Either policy, with host_kernels on: the jet by forward-over-reverse passes on the host
  /// kernels (host_mlp_hessian.hpp), differentiable in x's jet and the actor's parameters;
  /// nullopt where those do not serve (another device or dtype).
  std::optional<Jet> host_hessian_jet(const Jet& x) const;
  /// Whether physical_input_jet() takes the closed form for a jet in `inputs` directions.
  bool takes_closed_form(std::int64_t inputs) const { return !n_.discrete && inputs <= 2; }
  /// The closed form before the clip: the mean's jet (Gaussian policies).
  Jet mean_jet(const Jet& x) const;

  const ActorCritic& networks() const { return n_; }

 private:
  const ActorCritic& n_;
};

/// The policy at one state x, evaluated once for dreaming's two uses of it: the action's
/// distribution and, where physical_input_jet() takes the closed form, the jet a full-mode world
/// model's Lagrangian takes at x — the mean is that jet's value, so the actor's forward pass is not
/// run a second time (HostMlp beside the jet's value slot: ~5 % of dreaming, perf). At any other
/// state (an RK4 stage) the jet is the policy's own.
class PolicyAtState final : public Actor {
 public:
  PolicyAtState(const PolicyActor& policy, const at::Tensor& x);
  /// π(· | o(x)): from the mean's jet where one was evaluated, else the networks' host_policy().
  const ActionDistribution& distribution() const { return distribution_; }
  at::Tensor physical_input(const at::Tensor& x) const override { return policy_.physical_input(x); }
  Jet physical_input_jet(const Jet& x) const override;

 private:
  const PolicyActor& policy_;
  at::Tensor x_;   // the state [B, 2N]
  Jet jet_;        // the clipped mean's jet at x_ (undefined value: none evaluated)
  ActionDistribution distribution_;
};

}  // namespace athletes
