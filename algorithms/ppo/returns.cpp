#include "algorithms/ppo/returns.hpp"

namespace athletes {

std::vector<double> monte_carlo_returns(const RolloutRewards& r, double gamma) {
  const std::int64_t T = r.steps, B = r.envs;
  std::vector<double> returns(static_cast<std::size_t>(T * B));
  for (std::int64_t e = 0; e < B; ++e) {
    double next = r.last_value[e];
    for (std::int64_t t = T - 1; t >= 0; --t) {
      const std::int64_t i = t * B + e;
      const double after = r.terminated[i] ? 0.0 : r.truncated[i] ? r.bootstrap[i] : next;
      next = returns[static_cast<std::size_t>(i)] = r.reward[i] + gamma * after;
    }
  }
  return returns;
}

std::vector<double> gae_returns(const RolloutRewards& r, const double* values, double gamma, double lambda) {
  const std::int64_t T = r.steps, B = r.envs;
  std::vector<double> returns(static_cast<std::size_t>(T * B));
  for (std::int64_t e = 0; e < B; ++e) {
    double next_value = r.last_value[e], advantage = 0;
    for (std::int64_t t = T - 1; t >= 0; --t) {
      const std::int64_t i = t * B + e;
      const bool ended = r.terminated[i] || r.truncated[i];
      const double v_next = r.terminated[i] ? 0.0 : r.truncated[i] ? r.bootstrap[i] : next_value;
      const double delta = r.reward[i] + gamma * v_next - values[i];
      advantage = delta + (ended ? 0.0 : gamma * lambda * advantage);
      returns[static_cast<std::size_t>(i)] = advantage + values[i];
      next_value = values[i];
    }
  }
  return returns;
}

}  // namespace athletes
