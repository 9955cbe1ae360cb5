#include "environments/classic/classic_environment.hpp"

#include <ATen/ATen.h>

#include <stdexcept>

namespace athletes::classic {

EnvironmentSpec with_layout(EnvironmentSpec spec, ObservationLayout layout, std::vector<double> generalized_low,
                            std::vector<double> generalized_high) {
  spec.layout = layout;
  spec.state_low = generalized_low;
  spec.state_high = generalized_high;
  if (layout == ObservationLayout::generalized) {
    spec.observation_space = Space::box(std::move(generalized_low), std::move(generalized_high));
    spec.observation_names.clear();
    for (const auto& n : spec.coordinates.names) spec.observation_names.push_back(n);
    for (const auto& n : spec.coordinates.names) spec.observation_names.push_back(n + "_dot");
  }
  return spec;
}

ClassicEnvironmentBase::ClassicEnvironmentBase(EnvironmentSpec spec, const ClassicConfig& config,
                                               std::int64_t default_max_steps, std::int64_t generalized_size)
    : spec_(std::move(spec)),
      num_envs_(config.num_envs),
      obs_size_(spec_.observation_space.flat_size()),
      generalized_size_(generalized_size),
      rngs_(static_cast<std::size_t>(config.num_envs.value)),
      elapsed_(static_cast<std::size_t>(config.num_envs.value), 0),
      returns_(static_cast<std::size_t>(config.num_envs.value), 0.0) {
  spec_.num_envs = num_envs_;
  spec_.max_episode_steps = config.max_episode_steps.value_or(default_max_steps);
  if (spec_.max_episode_steps < 0) throw std::invalid_argument("max_episode_steps must be >= 0");
  for (auto& r : results_) {
    const auto f32 = at::TensorOptions().dtype(at::kFloat);
    r.observation = at::zeros({num_envs_, obs_size_}, f32);
    r.final_observation = at::zeros({num_envs_, obs_size_}, f32);
    r.reward = at::zeros({num_envs_}, at::kDouble);
    r.terminated = at::zeros({num_envs_}, at::kBool);
    r.truncated = at::zeros({num_envs_}, at::kBool);
    r.episode_return = at::zeros({num_envs_}, at::kDouble);
    r.episode_length = at::zeros({num_envs_}, at::kLong);
    r.state = at::zeros({num_envs_, generalized_size_}, at::kDouble);
    r.final_state = at::zeros({num_envs_, generalized_size_}, at::kDouble);
  }
  // Sub-environment i is seeded with i until reset(seed) is called.
  for (std::int64_t i = 0; i < num_envs_; ++i) rngs_[i].seed(static_cast<std::uint64_t>(i));
}

ClassicEnvironmentBase::Outputs ClassicEnvironmentBase::begin_outputs() {
  current_ ^= 1;
  StepResult& r = results_[current_];
  return {r.observation.data_ptr<float>(),      r.reward.data_ptr<double>(),
          r.terminated.data_ptr<bool>(),        r.truncated.data_ptr<bool>(),
          r.final_observation.data_ptr<float>(), r.episode_return.data_ptr<double>(),
          r.episode_length.data_ptr<std::int64_t>(), r.state.data_ptr<double>(),
          r.final_state.data_ptr<double>()};
}

StepResult ClassicEnvironmentBase::current_result() const { return results_[current_]; }

const std::int64_t* ClassicEnvironmentBase::discrete_actions(const at::Tensor& action) {
  if (action.numel() != num_envs_)
    throw std::invalid_argument(spec_.id + ": expected " + std::to_string(num_envs_) + " discrete actions, got a tensor of shape " +
                                c10::str(action.sizes()));
  at::Tensor a = action;
  if (a.scalar_type() != at::kLong || !a.is_contiguous() || !a.device().is_cpu()) {
    if (at::isFloatingType(a.scalar_type())) throw std::invalid_argument(spec_.id + ": discrete actions must be integers");
    action_buffer_ = a.to(at::kCPU, at::kLong).contiguous();
    a = action_buffer_;
  }
  const std::int64_t* p = a.data_ptr<std::int64_t>();
  const std::int64_t n = spec_.action_space.n;
  for (std::int64_t i = 0; i < num_envs_; ++i)
    if (p[i] < 0 || p[i] >= n)
      throw std::invalid_argument(spec_.id + ": action " + std::to_string(p[i]) + " is outside Discrete(" + std::to_string(n) + ")");
  return p;
}

const float* ClassicEnvironmentBase::box_actions(const at::Tensor& action) {
  const std::int64_t per_env = spec_.action_space.flat_size();
  if (action.numel() != num_envs_ * per_env)
    throw std::invalid_argument(spec_.id + ": expected " + std::to_string(num_envs_) + " actions of size " +
                                std::to_string(per_env) + ", got a tensor of shape " + c10::str(action.sizes()));
  if (action.scalar_type() == at::kFloat && action.is_contiguous() && action.device().is_cpu()) return action.data_ptr<float>();
  action_buffer_ = action.to(at::kCPU, at::kFloat).contiguous();
  return action_buffer_.data_ptr<float>();
}

double* ClassicEnvironmentBase::new_state_tensor(at::Tensor& out) const {
  out = at::empty({num_envs_, generalized_size_}, at::kDouble);
  return out.data_ptr<double>();
}

const bool* ClassicEnvironmentBase::read_mask(const at::Tensor& mask, at::Tensor& keep) const {
  if (mask.numel() != num_envs_) throw std::invalid_argument(spec_.id + ": reset mask of the wrong size");
  keep = mask.to(at::kCPU, at::kBool).contiguous();
  return keep.data_ptr<bool>();
}

const double* ClassicEnvironmentBase::read_state_tensor(const at::Tensor& x, at::Tensor& keep) const {
  if (x.dim() != 2 || x.size(0) != num_envs_ || x.size(1) != generalized_size_)
    throw std::invalid_argument(spec_.id + ": expected a state of shape [" + std::to_string(num_envs_) + ", " +
                                std::to_string(generalized_size_) + "], got " + c10::str(x.sizes()));
  keep = x.detach().to(at::kCPU, at::kDouble).contiguous();
  return keep.data_ptr<double>();
}

EpisodeProgress ClassicEnvironmentBase::progress() const {
  EpisodeProgress p;
  p.elapsed_steps = at::from_blob(const_cast<std::int64_t*>(elapsed_.data()), {num_envs_}, at::kLong).clone();
  p.episode_return = at::from_blob(const_cast<double*>(returns_.data()), {num_envs_}, at::kDouble).clone();
  return p;
}

void ClassicEnvironmentBase::set_progress(const EpisodeProgress& p) {
  auto e = p.elapsed_steps.to(at::kCPU, at::kLong).contiguous();
  auto r = p.episode_return.to(at::kCPU, at::kDouble).contiguous();
  if (e.numel() != num_envs_ || r.numel() != num_envs_) throw std::invalid_argument(spec_.id + ": progress of the wrong size");
  std::copy_n(e.data_ptr<std::int64_t>(), num_envs_, elapsed_.begin());
  std::copy_n(r.data_ptr<double>(), num_envs_, returns_.begin());
}

void ClassicEnvironmentBase::save_common(TensorMap& out, const std::string& prefix, const void* states,
                                         std::size_t bytes) const {
  at::Tensor raw = at::empty({static_cast<std::int64_t>(bytes)}, at::kByte);
  std::memcpy(raw.data_ptr(), states, bytes);
  out[prefix + "states"] = raw;
  at::Tensor rng = at::empty({num_envs_, 4}, at::kLong);
  auto* r = rng.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < num_envs_; ++i) {
    auto s = rngs_[i].state();
    for (int k = 0; k < 4; ++k) r[i * 4 + k] = static_cast<std::int64_t>(s[k]);
  }
  out[prefix + "rng"] = rng;
  auto p = progress();
  out[prefix + "elapsed_steps"] = p.elapsed_steps;
  out[prefix + "episode_return"] = p.episode_return;
  for (int k = 0; k < 2; ++k) {
    const auto& res = results_[k];
    const std::string pre = prefix + "result" + std::to_string(k) + ".";
    out[pre + "observation"] = res.observation.clone();
    out[pre + "final_observation"] = res.final_observation.clone();
    out[pre + "reward"] = res.reward.clone();
    out[pre + "terminated"] = res.terminated.clone();
    out[pre + "truncated"] = res.truncated.clone();
    out[pre + "episode_return"] = res.episode_return.clone();
    out[pre + "episode_length"] = res.episode_length.clone();
    out[pre + "state"] = res.state.clone();
    out[pre + "final_state"] = res.final_state.clone();
  }
  out[prefix + "current_result"] = at::scalar_tensor(static_cast<std::int64_t>(current_), at::kLong);
}

void ClassicEnvironmentBase::load_common(const TensorMap& in, const std::string& prefix, void* states,
                                         std::size_t bytes) {
  const auto& raw = require(in, prefix + "states");
  if (static_cast<std::size_t>(raw.numel()) != bytes)
    throw std::runtime_error(spec_.id + ": checkpoint holds a different number of environments");
  std::memcpy(states, raw.contiguous().data_ptr(), bytes);
  auto rng = require(in, prefix + "rng").contiguous();
  const auto* r = rng.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < num_envs_; ++i)
    rngs_[i].set_state({static_cast<std::uint64_t>(r[i * 4]), static_cast<std::uint64_t>(r[i * 4 + 1]),
                        static_cast<std::uint64_t>(r[i * 4 + 2]), static_cast<std::uint64_t>(r[i * 4 + 3])});
  set_progress({require(in, prefix + "elapsed_steps"), require(in, prefix + "episode_return")});
  for (int k = 0; k < 2; ++k) {
    auto& res = results_[k];
    const std::string pre = prefix + "result" + std::to_string(k) + ".";
    res.observation.copy_(require(in, pre + "observation"));
    res.final_observation.copy_(require(in, pre + "final_observation"));
    res.reward.copy_(require(in, pre + "reward"));
    res.terminated.copy_(require(in, pre + "terminated"));
    res.truncated.copy_(require(in, pre + "truncated"));
    res.episode_return.copy_(require(in, pre + "episode_return"));
    res.episode_length.copy_(require(in, pre + "episode_length"));
    res.state.copy_(require(in, pre + "state"));
    res.final_state.copy_(require(in, pre + "final_state"));
  }
  current_ = static_cast<int>(require(in, prefix + "current_result").item<std::int64_t>());
}

}  // namespace athletes::classic
