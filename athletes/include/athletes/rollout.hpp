#pragma once
// A rollout: T steps of B sub-environments, owned by whoever steps the environment (the runner,
// Dyna's planner), plus the step in flight after its last row. Row t holds the decision taken
// for o_t and the environment's reply to it (Alg. 8's indexing: r_{t+1} stands with o_t).
//
//   begin(o_t, x_t, decision)  -> the pending step
//   complete(reply)            -> row t written, previous actions updated, t + 1
//   full()                     -> T rows: the agent learns; clear() keeps the pending step, which
//                                 becomes row 0 of the next rollout once its reply arrives
#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "athletes/space.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

struct Decision;
struct EnvironmentSpec;
struct StepResult;

/// An action as critics and rollouts see it, [B, A'] float32: one-hot for Discrete (int64 [B]),
/// the value itself for a Box.
at::Tensor encode_action(const Space& action_space, const at::Tensor& action);

/// terminated ∨ truncated [B] on the host, in `buffer` (kept from step to step) where both flags
/// are contiguous host booleans — a tensor op per step would cost more than the loop — and
/// through the tensor ops otherwise.
const at::Tensor& episodes_ended(const StepResult& reply, at::Tensor& buffer);

class Rollout {
 public:
  /// `steps` rows of spec.num_envs sub-environments, on `device`.
  Rollout(const EnvironmentSpec& spec, std::int64_t steps, c10::Device device);

  std::int64_t steps() const { return steps_; }  // T
  std::int64_t envs() const { return envs_; }    // B
  std::int64_t size() const { return size_; }    // rows complete
  bool full() const { return size_ == steps_; }
  bool has_pending() const { return has_pending_; }

  /// The encoded previous action of each sub-environment [B, A'] (zeros where an episode starts).
  const at::Tensor& previous_action() const { return previous_action_; }
  /// Records `decision` as the step in flight for `observation` [B, obs] (and the generalised
  /// `state` [B, 2N] of a physical environment, else undefined).
  void begin(const at::Tensor& observation, const at::Tensor& state, const Decision& decision);
  /// The environment's reply to the pending step completes the next row.
  void complete(const StepResult& reply);
  /// Starts the next rollout: rows are dropped, the pending step and previous actions kept.
  void clear() { size_ = 0; }
  /// Forgets everything, the episodes in progress included (a new batch of episodes).
  void restart();

  // The rows, [T, B, ...] (the first size() are valid).
  at::Tensor observations;       // float32 [T, B, obs]
  at::Tensor states;             // float64 [T, B, 2N] (physical environments; else undefined)
  at::Tensor previous_actions;   // float32 [T, B, A'] encoded
  at::Tensor actions;            // as drawn: int64 [T, B] (Discrete) or float32 [T, B, A]
  at::Tensor applied_actions;    // as the environment took them (e.g. clipped into the Box), same shapes
  at::Tensor log_probs;          // float32 [T, B]
  at::Tensor values;             // float32 [T, B]
  at::Tensor rewards;            // float64 [T, B]
  at::Tensor terminated;         // bool [T, B]
  at::Tensor truncated;          // bool [T, B]
  at::Tensor next_observations;  // float32 [T, B, obs]: the observation reached (before any auto-reset)
  at::Tensor next_states;        // float64 [T, B, 2N]: the state reached (before any auto-reset)

  // The step in flight after the last row: o_T, x_T, and the decision taken for it.
  at::Tensor pending_observation, pending_state, pending_previous_action, pending_action, pending_applied_action,
      pending_log_prob, pending_value;

  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  // Every tensor by its checkpoint name (undefined ones are skipped).
  std::vector<std::pair<const char*, at::Tensor*>> named_tensors();

  Space action_space_;
  std::int64_t steps_, envs_, action_width_;
  std::int64_t size_ = 0;
  bool has_pending_ = false;
  at::Tensor previous_action_;
  at::Tensor done_;  // episodes_ended()'s buffer
};

}  // namespace athletes
