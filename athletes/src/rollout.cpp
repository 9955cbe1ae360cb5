#include "athletes/rollout.hpp"

#include <ATen/ATen.h>

#include <cstring>
#include <stdexcept>

#include "athletes/agent.hpp"
#include "athletes/environment.hpp"

namespace athletes {
namespace {

bool plain_host(const at::Tensor& dst, const at::Tensor& src) {
  return dst.is_cpu() && src.is_cpu() && dst.scalar_type() == src.scalar_type() && dst.is_contiguous() && src.is_contiguous();
}

// dst = src (same number of elements). A memcpy for host tensors of one type: a rollout step
// writes a dozen rows, and as tensor operations that is ~25 dispatches, more than the step's
// arithmetic (PPO at CartPole's sizes takes ~100 µs a step).
void assign(at::Tensor& dst, const at::Tensor& src) {
  if (!src.defined()) {
    dst.zero_();
  } else if (plain_host(dst, src) && src.numel() == dst.numel()) {
    std::memcpy(dst.data_ptr(), src.data_ptr(), static_cast<std::size_t>(dst.numel() * dst.element_size()));
  } else {
    dst.copy_(src.reshape(dst.sizes()));
  }
}

// rows[t] = src. On the host a memcpy at the row's offset: even the view rows[t] is an
// operator call and an allocation, and a step writes a dozen rows.
void assign_row(at::Tensor& rows, std::int64_t t, const at::Tensor& src) {
  const std::int64_t width = rows.numel() / rows.size(0);
  if (plain_host(rows, src) && src.numel() == width) {
    const auto bytes = static_cast<std::size_t>(width * rows.element_size());
    std::memcpy(static_cast<char*>(rows.data_ptr()) + t * bytes, src.data_ptr(), bytes);
    return;
  }
  at::Tensor row = rows.select(0, t);
  assign(row, src);
}

// rows[t] = where(done, final, current), row by row (the value reached before an auto-reset).
void assign_reached(at::Tensor& rows, std::int64_t t, const at::Tensor& done, const at::Tensor& final, const at::Tensor& current) {
  if (plain_host(rows, final) && plain_host(rows, current) && done.is_cpu() && done.is_contiguous()) {
    const std::int64_t B = rows.size(1), width = rows.numel() / (rows.size(0) * B), bytes = width * rows.element_size();
    const bool* d = done.data_ptr<bool>();
    auto* out = static_cast<char*>(rows.data_ptr()) + t * B * bytes;
    const auto* f = static_cast<const char*>(final.data_ptr());
    const auto* c = static_cast<const char*>(current.data_ptr());
    for (std::int64_t e = 0; e < B; ++e) std::memcpy(out + e * bytes, (d[e] ? f : c) + e * bytes, static_cast<std::size_t>(bytes));
    return;
  }
  at::Tensor row = rows.select(0, t);
  row.copy_(at::where(done.to(row.device()).reshape({-1, 1}), final.to(row.device()).reshape({row.size(0), -1}),
                      current.to(row.device()).reshape({row.size(0), -1}))
                .reshape(row.sizes()));
}

}  // namespace

at::Tensor encode_action(const Space& space, const at::Tensor& action) {
  const std::int64_t B = action.size(0);
  if (!space.is_discrete()) {
    // Most often already [B, flat] float32: returned as it is (the reshape was 4 % of a 4-environment
    // PPO run, perf: more than the environment's own step).
    if (action.dim() == 2 && action.size(1) == space.flat_size() && action.scalar_type() == at::kFloat) return action;
    return action.reshape({B, space.flat_size()}).to(at::kFloat);
  }
  if (at::isFloatingType(action.scalar_type())) return action;  // already one-hot or relaxed
  if (action.is_cpu()) {
    auto out = at::zeros({B, space.n}, at::kFloat);
    const auto a = action.to(at::kLong).contiguous();
    const std::int64_t* index = a.data_ptr<std::int64_t>();
    float* o = out.data_ptr<float>();
    for (std::int64_t e = 0; e < B; ++e) o[e * space.n + index[e]] = 1.0f;
    return out;
  }
  return at::one_hot(action.to(at::kLong), space.n).to(at::kFloat);
}

Rollout::Rollout(const EnvironmentSpec& spec, std::int64_t steps, c10::Device device)
    : action_space_(spec.action_space), steps_(steps), envs_(spec.num_envs) {
  const auto& space = spec.action_space;
  const bool discrete = space.is_discrete();
  action_width_ = discrete ? space.n : space.flat_size();
  const std::int64_t T = steps, B = envs_, O = spec.observation_space.flat_size();
  const auto f32 = at::TensorOptions().dtype(at::kFloat).device(device);
  observations = at::zeros({T, B, O}, f32);
  next_observations = at::zeros({T, B, O}, f32);
  previous_actions = at::zeros({T, B, action_width_}, f32);
  actions = discrete ? at::zeros({T, B}, f32.dtype(at::kLong)) : at::zeros({T, B, action_width_}, f32);
  applied_actions = at::zeros_like(actions);
  log_probs = at::zeros({T, B}, f32);
  values = at::zeros({T, B}, f32);
  rewards = at::zeros({T, B}, f32.dtype(at::kDouble));
  terminated = at::zeros({T, B}, f32.dtype(at::kBool));
  truncated = at::zeros({T, B}, f32.dtype(at::kBool));
  pending_observation = at::zeros({B, O}, f32);
  pending_previous_action = at::zeros({B, action_width_}, f32);
  pending_action = discrete ? at::zeros({B}, f32.dtype(at::kLong)) : at::zeros({B, action_width_}, f32);
  pending_applied_action = at::zeros_like(pending_action);
  pending_log_prob = at::zeros({B}, f32);
  pending_value = at::zeros({B}, f32);
  if (!spec.coordinates.names.empty()) {
    const auto S = static_cast<std::int64_t>(2 * spec.coordinates.size());
    states = at::zeros({T, B, S}, f32.dtype(at::kDouble));
    next_states = at::zeros({T, B, S}, f32.dtype(at::kDouble));
    pending_state = at::zeros({B, S}, f32.dtype(at::kDouble));
  }
  previous_action_ = at::zeros({B, action_width_}, f32);
}

void Rollout::restart() {
  size_ = 0;
  has_pending_ = false;
  previous_action_.zero_();
}

void Rollout::begin(const at::Tensor& observation, const at::Tensor& state, const Decision& decision) {
  if (observation.size(0) != envs_)
    throw std::invalid_argument("rollout of " + std::to_string(envs_) + " environments given " + std::to_string(observation.size(0)));
  assign(pending_observation, observation);
  if (pending_state.defined()) {
    if (!state.defined()) throw std::invalid_argument("a rollout of a physical environment needs its generalised states");
    assign(pending_state, state);
  }
  assign(pending_previous_action, previous_action_);
  assign(pending_action, decision.drawn());
  assign(pending_applied_action, decision.action);
  assign(pending_log_prob, decision.log_prob);
  assign(pending_value, decision.value);
  has_pending_ = true;
}

const at::Tensor& episodes_ended(const StepResult& reply, at::Tensor& buffer) {
  const at::Tensor& term = reply.terminated;
  const at::Tensor& trunc = reply.truncated;
  if (!(term.is_cpu() && trunc.is_cpu() && term.scalar_type() == at::kBool && trunc.scalar_type() == at::kBool &&
        term.is_contiguous() && trunc.is_contiguous())) {
    buffer = term.to(at::kBool).logical_or(trunc.to(at::kBool)).to(at::kCPU).contiguous();
    return buffer;
  }
  if (!buffer.defined() || buffer.numel() != term.numel() || buffer.scalar_type() != at::kBool) buffer = at::empty({term.numel()}, at::kBool);
  const bool* a = term.data_ptr<bool>();
  const bool* b = trunc.data_ptr<bool>();
  bool* d = buffer.data_ptr<bool>();
  for (std::int64_t e = 0; e < buffer.numel(); ++e) d[e] = a[e] || b[e];
  return buffer;
}

void Rollout::complete(const StepResult& reply) {
  if (!has_pending_) throw std::logic_error("Rollout::complete without a pending step");
  if (full()) throw std::logic_error("Rollout::complete on a full rollout (clear() it after the update)");
  const std::int64_t t = size_;
  assign_row(observations, t, pending_observation);
  assign_row(previous_actions, t, pending_previous_action);
  assign_row(actions, t, pending_action);
  assign_row(applied_actions, t, pending_applied_action);
  assign_row(log_probs, t, pending_log_prob);
  assign_row(values, t, pending_value);
  assign_row(rewards, t, reply.reward);  // (copy_ converts another dtype)
  assign_row(terminated, t, reply.terminated);
  assign_row(truncated, t, reply.truncated);
  const at::Tensor done = episodes_ended(reply, done_);
  assign_reached(next_observations, t, done, reply.final_observation.contiguous(), reply.observation.contiguous());
  if (states.defined()) {
    assign_row(states, t, pending_state);
    assign_reached(next_states, t, done, reply.final_state.contiguous(), reply.state.contiguous());
  }
  // Episodes that ended start again with "no previous action".
  const at::Tensor encoded = encode_action(action_space_, pending_action);
  if (plain_host(previous_action_, encoded) && done.is_cpu()) {
    const bool* d = done.data_ptr<bool>();
    const float* enc = encoded.data_ptr<float>();
    float* last = previous_action_.data_ptr<float>();
    const std::int64_t A = action_width_;
    for (std::int64_t e = 0; e < envs_; ++e)
      for (std::int64_t j = 0; j < A; ++j) last[e * A + j] = d[e] ? 0.0f : enc[e * A + j];
  } else {
    previous_action_.copy_(at::where(done.to(encoded.device()).unsqueeze(1), at::zeros_like(encoded), encoded));
  }
  size_ = t + 1;
  has_pending_ = false;
}

std::vector<std::pair<const char*, at::Tensor*>> Rollout::named_tensors() {
  return {{"observations", &observations},
          {"states", &states},
          {"previous_actions", &previous_actions},
          {"actions", &actions},
          {"applied_actions", &applied_actions},
          {"log_probs", &log_probs},
          {"values", &values},
          {"rewards", &rewards},
          {"terminated", &terminated},
          {"truncated", &truncated},
          {"next_observations", &next_observations},
          {"next_states", &next_states},
          {"pending.observation", &pending_observation},
          {"pending.state", &pending_state},
          {"pending.previous_action", &pending_previous_action},
          {"pending.action", &pending_action},
          {"pending.applied_action", &pending_applied_action},
          {"pending.log_prob", &pending_log_prob},
          {"pending.value", &pending_value},
          {"previous_action", &previous_action_}};
}

void Rollout::save(TensorMap& out, const std::string& prefix) const {
  for (const auto& [name, t] : const_cast<Rollout*>(this)->named_tensors())
    if (t->defined()) out[prefix + name] = t->cpu().clone();
  out[prefix + "size"] = at::scalar_tensor(size_, at::kLong);
  out[prefix + "has_pending"] = at::scalar_tensor(static_cast<std::int64_t>(has_pending_), at::kLong);
}

void Rollout::load(const TensorMap& in, const std::string& prefix) {
  for (auto& [name, t] : named_tensors()) {
    if (!t->defined()) continue;
    const at::Tensor& saved = require(in, prefix + name);
    if (saved.sizes() != t->sizes())
      throw std::runtime_error("checkpoint: '" + prefix + name + "' has shape " + c10::str(saved.sizes()) + ", this rollout " +
                               c10::str(t->sizes()) + " (another rollout length or number of environments?)");
    t->copy_(saved);
  }
  size_ = require(in, prefix + "size").item<std::int64_t>();
  has_pending_ = require(in, prefix + "has_pending").item<std::int64_t>() != 0;
}

}  // namespace athletes
