#pragma once
// What distinguishes one MuJoCo environment from another once the simulator steps it: its model,
// frame skip, reset noise, observation, reward and termination -- the parts of a Gymnasium
// `MujocoEnv` subclass. The rules on a state are written once as templates (task_rules.hpp) and
// serve the real step (doubles) and the differentiable Physics (tensors).
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>
#include <string>

#include "athletes/environment.hpp"
#include "environments/classic/pcg64.hpp"

namespace athletes::mujoco {

ATHLETES_ENUM(GymnasiumVersion, v4, v5)

/// Gymnasium's DEFAULT_CAMERA_CONFIG of a task: a free camera (or one tracking a body), used when
/// the model has no camera named "track" (Gymnasium's MujocoRenderer prefers that one).
struct CameraConfig {
  int track_body = -1;  // > 0: follow this body's subtree centre of mass
  double distance = 0;  // 0: MuJoCo's default (1.5 × the model's extent)
  double elevation = -45, azimuth = 90;  // degrees (mjv_defaultFreeCamera's)
};

struct Outcome {
  double reward;
  bool terminated;
};

class Task {
 public:
  virtual ~Task() = default;
  /// The shipped asset or file holding the MJCF model.
  virtual std::string model() const = 0;
  virtual int frame_skip() const = 0;
  virtual std::int64_t default_max_steps() const { return 1000; }
  virtual CameraConfig camera() const { return {}; }
  /// The joints the task is invariant to shifting (Coordinates::is_invariant): neither the
  /// dynamics nor the termination depend on their values, the reward only through their change.
  virtual std::vector<std::string> invariant_joints() const { return {}; }
  /// id, spaces, observation names and threshold in Gymnasium's layout (the environment adds the
  /// coordinates, state names, dt and the generalised layout).
  virtual EnvironmentSpec gymnasium_spec() const = 0;

  /// reset_model(): qpos = init_qpos + noise, all of qpos drawn first, then qvel.
  virtual void reset(classic::Pcg64& rng, const double* init_qpos, double* qpos, double* qvel, int nq, int nv) const = 0;
  /// The Gymnasium observation of (qpos, qvel), as float32 (Gymnasium keeps float64).
  virtual void observe(const double* qpos, const double* qvel, float* observation) const = 0;
  /// Reward and termination of a step that moved qpos_before to (qpos, qvel) under `action`
  /// (the raw action, before MuJoCo clamps it to ctrlrange).
  virtual Outcome outcome(const double* qpos_before, const double* qpos, const double* qvel, const float* action,
                          double dt) const = 0;

  // The same rules on generalised states x = (qpos, qvel) [B, 2N] and actions u [B, U].
  virtual at::Tensor observe(const at::Tensor& x) const = 0;
  virtual at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next, double dt) const = 0;
  virtual at::Tensor terminated(const at::Tensor& x) const = 0;
};

/// Gymnasium's reset_model for both tasks: qpos = init_qpos + U(−a, a), all of qpos drawn first,
/// then qvel = init_qvel (0) + U(−a, a).
inline void reset_with_uniform_noise(classic::Pcg64& rng, double a, const double* init_qpos, double* qpos, double* qvel,
                                     int nq, int nv) {
  for (int k = 0; k < nq; ++k) qpos[k] = init_qpos[k] + rng.uniform(-a, a);
  for (int k = 0; k < nv; ++k) qvel[k] = 0.0 + rng.uniform(-a, a);
}

}  // namespace athletes::mujoco
