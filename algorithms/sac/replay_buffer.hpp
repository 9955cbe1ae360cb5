#pragma once
// A ring buffer of transitions (o, a, r, o', terminated) for off-policy learning, with the
// generalised state x of o where asked (dreaming starts from it): the oldest rows are overwritten
// once `capacity` is reached; uniform minibatches. Its rows are saved with the agent, so a resumed
// run samples from the same data.
#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include "athletes/tensor_map.hpp"

namespace athletes {

class Rollout;

struct ReplayBatch {
  at::Tensor observations, actions, rewards, next_observations, terminated;  // float32 [N, ...]
  at::Tensor states;  // float64 [N, 2N'] where the buffer keeps them, else undefined
};

class ReplayBuffer {
 public:
  /// state_width 0: no states kept.
  ReplayBuffer(std::int64_t capacity, std::int64_t observation_width, std::int64_t action_width, std::int64_t state_width = 0);

  /// The rollout's complete rows (all sub-environments): `actions` as the policy drew them. A
  /// truncated step is stored as a transition that continues (o' is the observation reached
  /// before the auto-reset): only a termination cuts the bootstrap.
  void append(const Rollout& rollout);
  /// `size` rows drawn uniformly with replacement (Stable-Baselines3's sampling).
  ReplayBatch sample(std::int64_t size, at::Generator& generator) const;
  std::int64_t size() const { return size_; }
  std::int64_t capacity() const { return capacity_; }

  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  std::int64_t capacity_, size_ = 0, next_ = 0;  // next_: the row written next
  at::Tensor observations_, actions_, rewards_, next_observations_, terminated_;
  at::Tensor states_;  // undefined without state_width
};

}  // namespace athletes
