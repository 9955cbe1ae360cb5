#pragma once
// The differentiable definition of a physical environment's dynamics on torch tensors, in
// generalised coordinates x = (q, q̇). The real environment steps the same equations (one
// template, instantiated for double and for tensors), so the two agree to rounding.
#include <ATen/core/Tensor.h>

#include "athletes/config/types.hpp"
#include "athletes/environment.hpp"
#include "athletes/numerics/host_jet.hpp"
#include "athletes/numerics/jet.hpp"

namespace athletes {

ATHLETES_ENUM(Integrator, euler, semi_implicit_euler, rk4)

class Physics {
 public:
  virtual ~Physics() = default;
  virtual const Coordinates& coordinates() const = 0;
  virtual double dt() const = 0;
  /// The scheme the simulator integrates with (world models default to it).
  virtual Integrator integrator() const = 0;

  /// The physical input (force or torque, [B, U] float64) of an environment action:
  /// Discrete int64 [B] -> forces[a]; one-hot or relaxed [B, n] -> one_hot · forces; Box -> itself.
  virtual at::Tensor physical_input(const at::Tensor& action) const = 0;
  /// One simulator step x -> x' ([B, 2N]) under input u, differentiable in x and u, including
  /// the simulator's clipping and angle wrapping.
  virtual at::Tensor step(const at::Tensor& x, const at::Tensor& u) const = 0;
  /// Continuous-time accelerations q̈ (x, u) of the equations of motion.
  virtual at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const = 0;
  /// The environment's reward for x --u--> x_next, [B] (the same formula as the real step).
  virtual at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const = 0;
  /// The environment's termination rule on a state, bool [B].
  virtual at::Tensor terminated(const at::Tensor& x) const = 0;
  /// The Gymnasium-layout observation of a state, [B, obs], in x's dtype.
  virtual at::Tensor observe(const at::Tensor& x) const = 0;
  /// The observation's jet for the jet of a state (a full-mode world model differentiates the
  /// policy of observe(x) twice in x). This default takes observe()'s derivatives from autograd;
  /// a system whose observation is written in jet ops overrides it with one forward pass.
  virtual Jet observe_jet(const Jet& x) const;
  /// observe_jet on host memory (float32, no autograd graph), where the system writes its
  /// observation in the ops HostJet has too: false (and `out` untouched) where it does not.
  virtual bool observe_host_jet(const HostJet& x, HostJet& out) const { return false; }

  /// Mechanical energy (where the system defines one), [B].
  virtual bool has_energy() const { return false; }
  virtual at::Tensor kinetic_energy(const at::Tensor& x) const;
  virtual at::Tensor potential_energy(const at::Tensor& x) const;
  /// Work done by the input over one step from x to x_next, velocity averaged over the step.
  virtual at::Tensor actuator_work(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const;
};

}  // namespace athletes
