#include "algorithms/ppo/targets.hpp"

#include <ATen/ATen.h>

#include <cmath>

#include "algorithms/ppo/returns.hpp"
#include "athletes/rollout.hpp"

namespace athletes {

// Computed on the host for any device: T·B numbers in a backward recursion per environment,
// where a tensor operation per time step would cost more than the arithmetic.
RolloutBatch prepare_batch(const Rollout& r, const at::Tensor& bootstrap, const PPO::Config& config, ReturnScale& scale,
                           c10::Device device) {
  const std::int64_t T = r.size(), B = r.envs();
  const double gamma = config.gamma, lambda = config.gae_lambda;
  const double mu = scale.mean, sigma = scale.std;
  auto host = [&](const at::Tensor& x, at::ScalarType type) { return x.narrow(0, 0, T).to(at::kCPU, type).contiguous(); };
  const auto rew_t = host(r.rewards, at::kDouble), term_t = host(r.terminated, at::kBool), trunc_t = host(r.truncated, at::kBool);
  const auto boot_t = host(bootstrap, at::kFloat), val_t = host(r.values, at::kFloat);
  const auto last_t = r.pending_value.to(at::kCPU, at::kFloat).contiguous();  // v(o_T): the rollout ends mid-episode
  const float* boot = boot_t.data_ptr<float>();
  const float* val = val_t.data_ptr<float>();
  const float* last = last_t.data_ptr<float>();
  // Values on the raw return scale: the critic predicts standardised returns.
  auto raw = [&](float v) { return static_cast<double>(v) * sigma + mu; };
  std::vector<double> raw_values(static_cast<std::size_t>(T * B)), raw_boot(raw_values.size()), raw_last(static_cast<std::size_t>(B));
  for (std::size_t i = 0; i < raw_values.size(); ++i) {
    raw_values[i] = raw(val[i]);
    raw_boot[i] = raw(boot[i]);
  }
  for (std::int64_t e = 0; e < B; ++e) raw_last[static_cast<std::size_t>(e)] = raw(last[e]);
  RolloutRewards rewards;
  rewards.steps = T;
  rewards.envs = B;
  rewards.reward = rew_t.data_ptr<double>();
  rewards.terminated = term_t.data_ptr<bool>();
  rewards.truncated = trunc_t.data_ptr<bool>();
  rewards.bootstrap = raw_boot.data();
  rewards.last_value = raw_last.data();
  const bool monte_carlo = config.returns == ReturnEstimator::monte_carlo;
  const std::vector<double> returns =
      monte_carlo ? monte_carlo_returns(rewards, gamma) : gae_returns(rewards, raw_values.data(), gamma, lambda);
  const std::size_t count = returns.size();
  double r_mean = 0;
  for (double x : returns) r_mean += x;
  r_mean /= static_cast<double>(count);
  double r_std = 1.0;
  if (count > 1) {
    double squares = 0;
    for (double x : returns) squares += (x - r_mean) * (x - r_mean);
    r_std = std::sqrt(squares / static_cast<double>(count - 1));
  }
  // The critic's new scale: the batch's (Alg. 9), or (0, 1) when it regresses raw returns.
  const double center = config.standardize_returns ? r_mean : 0.0;
  const double spread = config.standardize_returns ? r_std + 1e-8 : 1.0;
  auto standardised = at::empty({T * B}, at::TensorOptions().dtype(at::kFloat));
  auto advantages = at::empty({T * B}, at::TensorOptions().dtype(at::kFloat));
  float* st = standardised.data_ptr<float>();
  float* adv = advantages.data_ptr<float>();
  for (std::size_t i = 0; i < count; ++i) {
    st[i] = static_cast<float>((returns[i] - center) / spread);
    // Alg. 9: R̃ − v_old (Monte Carlo); GAE's advantages on the same scale.
    adv[i] = monte_carlo ? st[i] - val[i] : static_cast<float>((returns[i] - raw_values[i]) / spread);
  }
  if (config.normalize_advantages) {
    double a_mean = 0, a_squares = 0;
    for (std::size_t i = 0; i < count; ++i) a_mean += adv[i];
    a_mean /= static_cast<double>(count);
    for (std::size_t i = 0; i < count; ++i) a_squares += (adv[i] - a_mean) * (adv[i] - a_mean);
    const double a_std = count > 1 ? std::sqrt(a_squares / static_cast<double>(count - 1)) : 0.0;
    for (std::size_t i = 0; i < count; ++i) adv[i] = static_cast<float>((adv[i] - a_mean) / (a_std + 1e-8));
  }
  RolloutBatch b;
  auto rows = [&](const at::Tensor& x) { return x.narrow(0, 0, T).reshape({T * B, -1}).contiguous(); };
  b.observations = rows(r.observations);
  b.actions = r.actions.dim() == 2 ? r.actions.narrow(0, 0, T).reshape({T * B}).contiguous() : rows(r.actions);
  b.previous_actions = rows(r.previous_actions);
  b.log_probs = r.log_probs.narrow(0, 0, T).reshape({T * B}).contiguous();
  b.values = r.values.narrow(0, 0, T).reshape({T * B}).contiguous();
  if (r.states.defined()) b.states = rows(r.states);
  b.returns = standardised.to(device);
  b.advantages = advantages.to(device);
  scale = {center, spread};
  return b;
}

}  // namespace athletes
