#pragma once
// A MuJoCo model as the differentiable Physics of its environment: the step runs MuJoCo on each
// row (reset, set_state, ctrl, frame_skip × mj_step, as the golden one-step cases do), and its
// gradient, wrapped as an autograd function, is MuJoCo's finite-difference transition Jacobian:
// mjd_transitionFD chained over the frame_skip sub-steps for Euler models, centered differences
// of the whole step for RK4 ones (2.2.2's mjd_transitionFD linearises the Euler step only).
#include <memory>
#include <mutex>
#include <vector>

#include "athletes/physics.hpp"
#include "environments/mujoco/mujoco_model.hpp"
#include "environments/mujoco/mujoco_task.hpp"

namespace athletes::mujoco {

class MujocoPhysics final : public Physics {
 public:
  MujocoPhysics(std::shared_ptr<const Task> task, std::shared_ptr<const Model> model, const EnvironmentSpec& spec);
  ~MujocoPhysics() override;

  const Coordinates& coordinates() const override { return spec_.coordinates; }
  double dt() const override { return spec_.dt; }
  Integrator integrator() const override;
  at::Tensor physical_input(const at::Tensor& action) const override;
  /// Differentiable in x and u (through mjd_transitionFD) when either requires grad.
  at::Tensor step(const at::Tensor& x, const at::Tensor& u) const override;
  /// q̈ of mj_forward (constraint forces included); not differentiable.
  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u) const override;
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override;
  at::Tensor terminated(const at::Tensor& x) const override;
  at::Tensor observe(const at::Tensor& x) const override;

  /// The generalised force of inputs u [B, U] on q [B, N]: the actuators' gear times u clamped to
  /// ctrlrange, on the joints they drive (the actuator map an input-affine model B·u learns).
  at::Tensor generalized_force(const at::Tensor& u) const;

  struct Linearised {
    at::Tensor next;              // [B, 2N] float64
    at::Tensor state_jacobian;    // [B, 2N, 2N]: ∂x'/∂x
    at::Tensor input_jacobian;    // [B, 2N, U]: ∂x'/∂u
  };
  /// The step in float64 and, if asked, its Jacobians (chained over the frame_skip sub-steps).
  Linearised step_rows(const at::Tensor& x, const at::Tensor& u, bool jacobians) const;

 private:
  DataPtr acquire() const;
  void release(DataPtr d) const;
  void set_row(Data& d, const double* x, const double* u) const;

  std::shared_ptr<const Task> task_;
  std::shared_ptr<const Model> model_;
  EnvironmentSpec spec_;
  mutable std::mutex mutex_;
  mutable std::vector<DataPtr> spare_;
};

}  // namespace athletes::mujoco
