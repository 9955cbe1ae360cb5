#pragma once
// The batched MuJoCo environment: one compiled model, one simulation data per sub-environment,
// stepped as Gymnasium's MujocoEnv does (ctrl = action, frame_skip × mj_step,
// mj_rnePostConstraint) with the Task's observation, reward, termination and reset. Sub-environments
// step in parallel on a WorkerPool when `threads` > 1; each one's results depend only on its own
// data and random stream, so they are the same whatever the thread count.
#include <memory>
#include <optional>
#include <vector>

#include "athletes/worker_pool.hpp"
#include "environments/classic/classic_environment.hpp"
#include "environments/mujoco/mujoco_model.hpp"
#include "environments/mujoco/mujoco_task.hpp"

namespace athletes::mujoco {

/// What every MuJoCo environment's config holds besides its task's own keys.
struct CommonOptions {
  std::int64_t num_envs = 1;
  std::optional<std::int64_t> max_episode_steps;
  ObservationLayout observation = ObservationLayout::gymnasium;
  bool autoreset = true;
  std::int64_t threads = 1;
  std::string model;  // empty: the task's shipped model
};

class MujocoEnvironment : public classic::ClassicEnvironmentBase {
 public:
  MujocoEnvironment(std::shared_ptr<const Task> task, const CommonOptions& options);
  ~MujocoEnvironment() override;

  StepResult reset(std::optional<std::uint64_t> seed) override;
  StepResult reset_where(const at::Tensor& mask) override;
  StepResult step(const at::Tensor& action) override;
  at::Tensor state() const override;
  StepResult set_state(const at::Tensor& x) override;
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;
  std::shared_ptr<const Physics> physics() const override { return physics_; }
  /// MuJoCo's own renderer in an offscreen OSMesa context (mujoco_renderer.cpp); Gymnasium's
  /// 480 × 480 at 1 / dt frames a second.
  RenderInfo render_info() const override;
  std::unique_ptr<StateRenderer> make_renderer(RenderSize size) const override;

  const Model& model() const { return *model_; }
  /// Sub-environment i's simulation data (for viewers and renderers; do not step it).
  const Data& data(std::int64_t i) const { return *data_[static_cast<std::size_t>(i)]; }

 private:
  MujocoEnvironment(std::shared_ptr<const Task> task, const CommonOptions& options, std::shared_ptr<const Model> model);
  void start_episode(std::int64_t i);
  void write_outputs(std::int64_t i, float* observation, double* state) const;
  StepResult start_episodes(const bool* mask);
  std::vector<double> pack_states() const;

  std::shared_ptr<const Task> task_;
  std::shared_ptr<const Model> model_;
  std::vector<DataPtr> data_;
  std::shared_ptr<const Physics> physics_;
  ObservationLayout layout_;
  bool autoreset_;
  int nq_, nv_, nu_;
  std::vector<double> qpos_before_;  // [B, nq] scratch of the step
  std::unique_ptr<WorkerPool> pool_;
};

/// The environment spec of a task on a model: the task's Gymnasium spec plus the action space
/// (from the actuators' ctrlrange), coordinates (q = qpos, hinges are angles), state names
/// (qpos0.., qvel0..), dt = timestep × frame_skip, in the chosen observation layout.
EnvironmentSpec mujoco_spec(const Task& task, const Model& model, ObservationLayout layout);

}  // namespace athletes::mujoco
