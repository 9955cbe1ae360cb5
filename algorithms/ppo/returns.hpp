#pragma once
// The return targets of a T × B rollout (thesis Alg. 8 and GAE(λ)), on the raw return scale.
// Row t holds r_{t+1}, the reply to the action taken at o_t (Alg. 8's row indexing), and whether
// the episode terminated or was truncated there; rows are time-major (index t·B + e).
#include <cstdint>
#include <vector>

namespace athletes {

struct RolloutRewards {
  std::int64_t steps = 0, envs = 0;  // T, B
  const double* reward = nullptr;    // [T, B]
  const bool* terminated = nullptr;  // [T, B]
  const bool* truncated = nullptr;   // [T, B]
  const double* bootstrap = nullptr;   // [T, B] v(final observation), read where truncated only
  const double* last_value = nullptr;  // [B] v(o_T): the buffer ends mid-episode
};

/// Alg. 8: R_t = r_{t+1} + γ R_{t+1}; nothing follows a termination, v(o_final) follows a
/// truncation, v(o_T) the last row.
std::vector<double> monte_carlo_returns(const RolloutRewards& rollout, double gamma);

/// GAE(λ): R_t = A_t + v(o_t), A_t = δ_t + γλ A_{t+1} within an episode,
/// δ_t = r_{t+1} + γ v_next − v(o_t), with v_next = 0 after a termination, v(o_final) after a
/// truncation. λ = 1 gives the Monte-Carlo returns, λ = 0 the one-step TD targets.
std::vector<double> gae_returns(const RolloutRewards& rollout, const double* values, double gamma, double lambda);

}  // namespace athletes
