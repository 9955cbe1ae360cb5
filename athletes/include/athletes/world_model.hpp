#pragma once
// A world model predicts the next generalised state x' = (q', q̇') from x and an action's
// physical input, differentiably (the dreaming update backpropagates through it).
#include <ATen/core/Tensor.h>

#include <memory>
#include <string>

#include "athletes/numerics/jet.hpp"
#include "athletes/metrics.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

class Agent;

/// The actor inside a world model (LNNc in full mode evaluates it at every integrator stage):
/// the physical input u(x) with gradient.
class Actor {
 public:
  virtual ~Actor() = default;
  /// x [B, 2N] generalised state -> u [B, U], differentiable in x and the actor's parameters.
  virtual at::Tensor physical_input(const at::Tensor& x) const = 0;
  /// The jet of u(x) for the jet of x (full-mode LNNc propagates derivatives through the actor).
  /// This default differentiates physical_input() with autograd (one backward per output and
  /// per output and input dimension); an actor that knows its layers overrides it.
  virtual Jet physical_input_jet(const Jet& x) const;
};

/// An actor whose derivatives (∂u/∂x, ∂²u/∂x²) are constants of the backward pass: the gradient
/// reaches the wrapped actor's parameters, and the state, through the value u(x) only. In a
/// full-mode LNNc the actor's derivatives shape the model's effective mass; Dreaming's
/// `stop_actor_derivatives` keeps the policy from improving its dreamed values by reshaping it.
class ActorWithConstantDerivatives final : public Actor {
 public:
  explicit ActorWithConstantDerivatives(const Actor& actor) : actor_(actor) {}
  at::Tensor physical_input(const at::Tensor& x) const override { return actor_.physical_input(x); }
  Jet physical_input_jet(const Jet& x) const override;

 private:
  const Actor& actor_;
};

class TransitionBuffer;

/// A prediction of the next state with how far its model is unsure of it.
struct Prediction {
  at::Tensor next;          // x' [B, 2N], as dynamics() gives it
  at::Tensor disagreement;  // [B] an ensemble's spread of x' (epistemic); undefined for a single model
};

class WorldModel {
 public:
  virtual ~WorldModel() = default;
  /// x [B, 2N], u [B, U] -> x' [B, 2N]; `actor` may be null.
  virtual at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor = nullptr) const = 0;
  /// dynamics() with the disagreement of the model's members, where it has members.
  virtual Prediction predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor = nullptr) const {
    return {dynamics(x, u, actor), {}};
  }
  /// Predicted reward [B] of x --u--> x_next.
  virtual at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const = 0;
  /// Probability [B] that the episode continues after reaching x_next.
  virtual at::Tensor continues(const at::Tensor& x_next) const = 0;
  /// Fits the model to recorded transitions; nothing to learn for ground truth.
  virtual Metrics update(const TransitionBuffer& data, const Actor* actor) = 0;

  virtual void save(TensorMap& out, const std::string& prefix) const = 0;
  virtual void load(const TensorMap& in, const std::string& prefix) = 0;

  /// How far from breaking its own physics the model is at (x, u): [B] float64, > 0 where its
  /// equations hold, <= 0 where they do not (a Lagrangian model: its mass matrix ∂²L/∂q̇² no
  /// longer positive definite, so its accelerations mean nothing); undefined for a model with no
  /// such notion. A diagnostic (`athletes world eval`), off the hot path.
  virtual at::Tensor physical_margin(const at::Tensor& x, const at::Tensor& u, const Actor* actor = nullptr) const {
    (void)x, (void)u, (void)actor;
    return {};
  }

  /// Whether dynamics() evaluates the actor's jet at x itself (a full-mode LNNc: the actor inside
  /// its Lagrangian), so that a caller needing the policy at x too can evaluate both at once.
  virtual bool takes_actor_jet() const { return false; }

  /// The learned dynamics as equations a person can read (`athletes world show`), or empty for a
  /// model that has none (networks).
  virtual std::string equations() const { return {}; }
};

}  // namespace athletes
