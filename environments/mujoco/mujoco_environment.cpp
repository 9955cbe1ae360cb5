#include "environments/mujoco/mujoco_environment.hpp"

#include <ATen/ATen.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "environments/mujoco/mujoco_physics.hpp"

namespace athletes::mujoco {
namespace {

classic::ClassicConfig classic_config(const CommonOptions& o) {
  classic::ClassicConfig c;
  c.num_envs = o.num_envs;
  c.max_episode_steps = o.max_episode_steps;
  c.observation = o.observation;
  c.autoreset = o.autoreset;
  return c;
}

}  // namespace

EnvironmentSpec mujoco_spec(const Task& task, const Model& m, ObservationLayout layout) {
  EnvironmentSpec s = task.gymnasium_spec();
  s.dt = m.opt.timestep * task.frame_skip();  // Gymnasium's MujocoEnv.dt, in that order
  std::vector<double> low(static_cast<std::size_t>(m.nu)), high(static_cast<std::size_t>(m.nu));
  for (int a = 0; a < m.nu; ++a) {
    // Gymnasium's action space is the actuators' ctrlrange (a float32 Box).
    low[a] = static_cast<float>(m.actuator_ctrlrange[2 * a]);
    high[a] = static_cast<float>(m.actuator_ctrlrange[2 * a + 1]);
  }
  s.action_space = Space::box(low, high);
  const auto joints = scalar_joint_names(m);
  if (m.nq != m.nv || static_cast<int>(joints.size()) != m.nq)
    throw std::runtime_error(s.id + ": the model's state is not (q, q̇) of scalar joints");
  s.coordinates.names = joints;
  for (int j = 0; j < m.njnt; ++j) s.coordinates.is_angle.push_back(m.jnt_type[j] == mjJNT_HINGE);
  const auto invariant = task.invariant_joints();
  for (const auto& name : invariant)
    if (std::find(joints.begin(), joints.end(), name) == joints.end())
      throw std::runtime_error(s.id + ": no joint '" + name + "' to be invariant in its model");
  for (const auto& name : joints) s.coordinates.is_invariant.push_back(std::find(invariant.begin(), invariant.end(), name) != invariant.end());
  for (int k = 0; k < m.nq; ++k) s.state_names.push_back("qpos" + std::to_string(k));
  for (int k = 0; k < m.nv; ++k) s.state_names.push_back("qvel" + std::to_string(k));
  s.reference_abs_tolerance = 1e-9;
  // MuJoCo's joint limits are soft constraints, which states may exceed: no hard state bounds.
  const std::vector<double> unbounded_low(2 * m.nq, -HUGE_VAL), unbounded_high(2 * m.nq, HUGE_VAL);
  return classic::with_layout(s, layout, unbounded_low, unbounded_high);
}

MujocoEnvironment::MujocoEnvironment(std::shared_ptr<const Task> task, const CommonOptions& options)
    : MujocoEnvironment(task, options, load_model(options.model.empty() ? task->model() : options.model)) {}

MujocoEnvironment::MujocoEnvironment(std::shared_ptr<const Task> task, const CommonOptions& options,
                                     std::shared_ptr<const Model> model)
    : ClassicEnvironmentBase(mujoco_spec(*task, *model, options.observation), classic_config(options),
                             task->default_max_steps(), 2 * model->nq),
      task_(std::move(task)),
      model_(std::move(model)),
      layout_(options.observation),
      autoreset_(options.autoreset),
      nq_(model_->nq),
      nv_(model_->nv),
      nu_(model_->nu),
      qpos_before_(static_cast<std::size_t>(num_envs_ * model_->nq)) {
  if (options.threads < 1) throw std::invalid_argument(spec_.id + ": threads must be >= 1");
  for (std::int64_t i = 0; i < num_envs_; ++i) {
    data_.push_back(make_data(*model_));
    mj_forward(model_.get(), data_.back().get());
  }
  physics_ = std::make_shared<const MujocoPhysics>(task_, model_, spec_);
  const auto threads = std::min<std::int64_t>(options.threads, num_envs_);
  if (threads > 1) pool_ = std::make_unique<WorkerPool>(static_cast<int>(threads));
}

MujocoEnvironment::~MujocoEnvironment() = default;

void MujocoEnvironment::start_episode(std::int64_t i) {
  // MujocoEnv.reset: mj_resetData, reset_model() (noise on init_qpos = qpos0, init_qvel = 0), then
  // set_state's mj_forward.
  mjData* d = data_[i].get();
  mj_resetData(model_.get(), d);
  task_->reset(rngs_[i], model_->qpos0, d->qpos, d->qvel, nq_, nv_);
  mj_forward(model_.get(), d);
  elapsed_[i] = 0;
  returns_[i] = 0;
}

void MujocoEnvironment::write_outputs(std::int64_t i, float* observation, double* state) const {
  const mjData* d = data_[i].get();
  if (layout_ == ObservationLayout::gymnasium) {
    task_->observe(d->qpos, d->qvel, observation);
  } else {
    for (int k = 0; k < nq_; ++k) observation[k] = static_cast<float>(d->qpos[k]);
    for (int k = 0; k < nv_; ++k) observation[nq_ + k] = static_cast<float>(d->qvel[k]);
  }
  std::copy_n(d->qpos, nq_, state);
  std::copy_n(d->qvel, nv_, state + nq_);
}

StepResult MujocoEnvironment::start_episodes(const bool* mask) {
  Outputs out = begin_outputs();
  auto chunk = [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      if (!mask || mask[i]) start_episode(i);
      write_outputs(i, out.observation + i * obs_size_, out.state + i * generalized_size_);
      out.reward[i] = 0;
      out.terminated[i] = out.truncated[i] = false;
      out.episode_return[i] = 0;
      out.episode_length[i] = 0;
    }
  };
  if (pool_) pool_->parallel_for(num_envs_, chunk);
  else chunk(0, num_envs_);
  return current_result();
}

StepResult MujocoEnvironment::reset(std::optional<std::uint64_t> seed) {
  if (seed)
    for (std::int64_t i = 0; i < num_envs_; ++i) rngs_[i].seed(*seed + static_cast<std::uint64_t>(i));
  return start_episodes(nullptr);
}

StepResult MujocoEnvironment::reset_where(const at::Tensor& mask) {
  at::Tensor keep;
  return start_episodes(read_mask(mask, keep));
}

StepResult MujocoEnvironment::step(const at::Tensor& action) {
  const float* actions = box_actions(action);
  Outputs out = begin_outputs();
  const std::int64_t limit = spec_.max_episode_steps;
  const int frame_skip = task_->frame_skip();
  const double dt = spec_.dt;
  auto chunk = [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      mjData* d = data_[i].get();
      const float* a = actions + i * nu_;
      double* before = qpos_before_.data() + i * nq_;
      std::copy_n(d->qpos, nq_, before);
      // do_simulation: ctrl[:] = action (float32 -> float64; MuJoCo clamps it to ctrlrange).
      for (int k = 0; k < nu_; ++k) d->ctrl[k] = a[k];
      for (int k = 0; k < frame_skip; ++k) mj_step(model_.get(), d);
      mj_rnePostConstraint(model_.get(), d);
      const Outcome o = task_->outcome(before, d->qpos, d->qvel, a, dt);
      const std::int64_t t = ++elapsed_[i];
      returns_[i] += o.reward;
      const bool truncated = limit > 0 && t >= limit;
      out.reward[i] = o.reward;
      out.terminated[i] = o.terminated;
      out.truncated[i] = truncated;
      if (o.terminated || truncated) {
        write_outputs(i, out.final_observation + i * obs_size_, out.final_state + i * generalized_size_);
        out.episode_return[i] = returns_[i];
        out.episode_length[i] = t;
        if (autoreset_) start_episode(i);  // same-step auto-reset
      } else {
        out.episode_return[i] = 0;
        out.episode_length[i] = 0;
      }
      write_outputs(i, out.observation + i * obs_size_, out.state + i * generalized_size_);
    }
  };
  if (pool_) pool_->parallel_for(num_envs_, chunk);
  else chunk(0, num_envs_);
  return current_result();
}

at::Tensor MujocoEnvironment::state() const {
  at::Tensor x;
  double* p = new_state_tensor(x);
  for (std::int64_t i = 0; i < num_envs_; ++i) {
    std::copy_n(data_[i]->qpos, nq_, p + i * generalized_size_);
    std::copy_n(data_[i]->qvel, nv_, p + i * generalized_size_ + nq_);
  }
  return x;
}

StepResult MujocoEnvironment::set_state(const at::Tensor& x) {
  at::Tensor keep;
  const double* p = read_state_tensor(x, keep);
  Outputs out = begin_outputs();
  for (std::int64_t i = 0; i < num_envs_; ++i) {
    // MujocoEnv.set_state: qpos, qvel, then mj_forward (the solver's warm start is kept).
    mjData* d = data_[i].get();
    std::copy_n(p + i * generalized_size_, nq_, d->qpos);
    std::copy_n(p + i * generalized_size_ + nq_, nv_, d->qvel);
    mj_forward(model_.get(), d);
    write_outputs(i, out.observation + i * obs_size_, out.state + i * generalized_size_);
    out.reward[i] = 0;
    out.terminated[i] = out.truncated[i] = false;
    out.episode_return[i] = 0;
    out.episode_length[i] = 0;
  }
  return current_result();
}

// What continues a simulation exactly: time, qpos, qvel, act, ctrl and the constraint solver's
// warm start (a resumed run would otherwise differ in the solver's last iterations).
std::vector<double> MujocoEnvironment::pack_states() const {
  const int na = model_->na;
  std::vector<double> packed;
  packed.reserve(static_cast<std::size_t>(num_envs_ * (1 + nq_ + 2 * nv_ + na + nu_)));
  for (const auto& d : data_) {
    packed.push_back(d->time);
    packed.insert(packed.end(), d->qpos, d->qpos + nq_);
    packed.insert(packed.end(), d->qvel, d->qvel + nv_);
    packed.insert(packed.end(), d->act, d->act + na);
    packed.insert(packed.end(), d->ctrl, d->ctrl + nu_);
    packed.insert(packed.end(), d->qacc_warmstart, d->qacc_warmstart + nv_);
  }
  return packed;
}

void MujocoEnvironment::save(TensorMap& out, const std::string& prefix) const {
  const auto packed = pack_states();
  save_common(out, prefix, packed.data(), packed.size() * sizeof(double));
}

void MujocoEnvironment::load(const TensorMap& in, const std::string& prefix) {
  std::vector<double> packed = pack_states();
  load_common(in, prefix, packed.data(), packed.size() * sizeof(double));
  const int na = model_->na;
  const double* p = packed.data();
  for (auto& d : data_) {
    mj_resetData(model_.get(), d.get());
    d->time = *p++;
    std::copy_n(p, nq_, d->qpos);
    p += nq_;
    std::copy_n(p, nv_, d->qvel);
    p += nv_;
    std::copy_n(p, na, d->act);
    p += na;
    std::copy_n(p, nu_, d->ctrl);
    p += nu_;
    mj_forward(model_.get(), d.get());  // the derived quantities (positions, contacts) for viewers
    std::copy_n(p, nv_, d->qacc_warmstart);  // after it: the next step starts where the saved one would
    p += nv_;
  }
}

}  // namespace athletes::mujoco
