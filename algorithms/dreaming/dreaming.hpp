#pragma once
// The dreaming update (thesis Alg. 4) for any agent family: the actor's values along imagined
// rollouts through a differentiable world model, maximised by the actor's optimizer. PPO's
// `Dreaming` updater and SAC's `dreaming:` are this one loop, each agent family supplying its
// policy and critic through `Dreamable`.
#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "algorithms/batch_size.hpp"
#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/types.hpp"
#include "athletes/metrics.hpp"
#include "athletes/registry.hpp"
#include "athletes/spec.hpp"
#include "athletes/tensor_map.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

class FlatAdamW;

struct DreamingConfig {
  config::Bounded<std::int64_t, 1, 1000> horizon = 5;
  config::Bounded<std::int64_t, 0, 100000> num_sgd_iters = 30;
  BatchSize batch_size;  // `all`: every start state every iteration
  config::Bounded<std::int64_t, 1, 10000000> chunk_size = 4096;  // samples per backward pass
  config::Bounded<double, 0.0, 100.0> action_noise = 0.1;        // ε's standard deviation
  config::Bounded<double, 0.0, 1000.0> max_grad_norm = 0.5;
  bool borrow_termination = false;  // true: the real environment's rule instead of the continue head
  std::optional<config::Bounded<double, 0.0, 1000.0>> support_margin;  // unset: values count anywhere
  bool from_imagined = true;          // false: imagined data gives no start states
  bool when_model_distrusted = true;  // false: no dreaming while the context distrusts the model
  bool clip_critic_action = false;    // the critic sees clip(a) instead of the unclipped a
  config::Bounded<double, 0.0, 1000.0> kl_coef = 0.0;  // KL(π_before ‖ π_θ) at the start states
  std::optional<config::Bounded<double, 0.0, 1.0>> lr;  // unset: the actor's learning rate
  // Adam moments of its own for the actor's dreaming steps, instead of sharing the agent's: the
  // two objectives' gradients differ in scale, and each then sets the other's step sizes.
  bool own_optimizer_state = false;
  // With an ensemble world model: values count only while its members' disagreement on the
  // step stays within this (M2AC's mask); unset: wherever.
  std::optional<config::Bounded<double, 0.0, 1e6>> max_disagreement;
  // The third path to the actor: through its derivatives inside a full-mode world model's
  // Lagrangian (the model's effective mass depends on the policy). True: cut; the action's
  // paths (into the model and into the critic) stay.
  bool stop_actor_derivatives = false;
  Spec<WorldModel> world_model;    // used when the update context carries none
  std::string metrics_prefix = "Dreaming";  // its metrics as Dreaming.loss, ...

  static std::optional<std::string> retired(std::string_view key) {
    if (key == "model_termination")
      return "the world model's continue head is the default now; `borrow_termination: true` takes the real rule";
    return std::nullopt;
  }
};

/// What dreaming needs of an agent family: its policy at imagined generalised states,
/// differentiable in the actor's parameters, and its critic's value of the state an action led to.
class Dreamable {
 public:
  /// The policy's choice at x for one imagined step.
  struct Choice {
    at::Tensor action;   // in the critic's encoding, differentiable in the actor's parameters
    at::Tensor input;    // the physical input u the world model applies
    at::Tensor applied;  // the action as the environment would apply it (clipped); undefined: no box
    std::shared_ptr<const Actor> inside;  // the actor as the world model evaluates it at x
  };
  /// The policy before an update at fixed observations: the trust region's centre.
  class Snapshot {
   public:
    virtual ~Snapshot() = default;
    /// KL(π_before ‖ π_θ) [R] at the rows `rows` of the snapshot's observations, `observations` those rows.
    virtual at::Tensor kl(const at::Tensor& rows, const at::Tensor& observations) const = 0;
  };

  virtual ~Dreamable() = default;
  /// The action at x with exploration noise of standard deviation `noise` (reparameterised, drawn
  /// from `generator`). `actor_jet_at_x`: the world model will take the actor's jet at x, so an
  /// agent that can evaluate both at once may do so.
  virtual Choice choose(const at::Tensor& x, double noise, bool actor_jet_at_x, at::Generator& generator) const = 0;
  /// The critic's value [B] of the state x_next that `action` (as choose() gave it) led to.
  virtual at::Tensor value(const at::Tensor& x_next, const at::Tensor& action) const = 0;
  virtual FlatAdamW& actor_optimizer() const = 0;
  /// Clears what the dreaming loss left on the critic's parameters (it was only a path for the gradient).
  virtual void clear_critic_gradients() const = 0;
  virtual std::unique_ptr<Snapshot> snapshot(const at::Tensor& observations) const = 0;
};

/// Where dreaming starts: generalised states with their observations, and the returns the critic
/// was fitted to (for the diagnostics; undefined where the agent has none).
struct DreamStarts {
  at::Tensor states;          // [N, 2N']
  at::Tensor observations;    // [N, obs]
  at::Tensor fitted_returns;  // [N] or undefined
};

class Dreamer {
 public:
  Dreamer(const DreamingConfig& config, BuildContext& ctx);
  ~Dreamer();
  Dreamer(Dreamer&&) noexcept;

  const DreamingConfig& config() const;
  /// num_sgd_iters steps of the actor on batch_size start states each; the world model is the
  /// context's, else the config's own.
  Metrics update(const Dreamable& agent, const DreamStarts& starts, const UpdateContext& context);
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace athletes
