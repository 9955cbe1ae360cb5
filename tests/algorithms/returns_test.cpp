// PPO's return targets (Alg. 8, GAE(λ)): terminations, truncations with bootstrapping, and the
// rollout's end, against hand-computed values and GAE's limits λ = 1 and λ = 0.
#include <catch2/catch.hpp>

#include <random>

#include "algorithms/ppo/returns.hpp"

using namespace athletes;

namespace {

// A rollout of at most 32 rows; bool arrays, as RolloutRewards reads them.
struct Rollout {
  std::int64_t T, B;
  std::vector<double> reward, bootstrap, last, values;
  bool terminated[32] = {}, truncated[32] = {};

  RolloutRewards view() const {
    RolloutRewards r;
    r.steps = T;
    r.envs = B;
    r.reward = reward.data();
    r.terminated = terminated;
    r.truncated = truncated;
    r.bootstrap = bootstrap.data();
    r.last_value = last.data();
    return r;
  }
};

// One environment, four steps of reward 1; bootstraps 7, 8, 9, 11; v(o_T) = 10.
Rollout one_env(std::vector<int> term, std::vector<int> trunc) {
  Rollout r{4, 1, {1, 1, 1, 1}, {7, 8, 9, 11}, {10}, {0.5, 1.5, 2.5, 3.5}};
  for (std::size_t i = 0; i < 4; ++i) {
    r.terminated[i] = term[i] != 0;
    r.truncated[i] = trunc[i] != 0;
  }
  return r;
}

}  // namespace

TEST_CASE("Monte-Carlo returns stop at terminations, bootstrap truncations and the rollout's end", "[ppo][returns]") {
  const double g = 0.5;
  {  // No episode ends: R3 = 1 + ½·10 = 6, then 4, 3, 2.5.
    auto r = one_env({0, 0, 0, 0}, {0, 0, 0, 0});
    CHECK(monte_carlo_returns(r.view(), g) == std::vector<double>{2.5, 3, 4, 6});
  }
  {  // Terminated at t = 1: nothing follows it.
    auto r = one_env({0, 1, 0, 0}, {0, 0, 0, 0});
    CHECK(monte_carlo_returns(r.view(), g) == std::vector<double>{1.5, 1, 4, 6});
  }
  {  // Truncated at t = 1: v(o_final) = 8 follows it.
    auto r = one_env({0, 0, 0, 0}, {0, 1, 0, 0});
    CHECK(monte_carlo_returns(r.view(), g) == std::vector<double>{3.5, 5, 4, 6});
  }
  {  // Terminated and truncated at once (the time limit on a terminal step): a termination.
    auto r = one_env({0, 1, 0, 0}, {0, 1, 0, 0});
    CHECK(monte_carlo_returns(r.view(), g) == std::vector<double>{1.5, 1, 4, 6});
  }
}

TEST_CASE("GAE(λ): one-step TD targets at λ = 0, the Monte-Carlo returns at λ = 1", "[ppo][returns]") {
  const double g = 0.5;
  {  // λ = 0: R_t = r + γ v_next; v_next = v(o_{t+1}), 0 after the termination, 10 = v(o_T) at the end.
    auto r = one_env({0, 1, 0, 0}, {0, 0, 0, 0});
    CHECK(gae_returns(r.view(), r.values.data(), g, 0.0) == std::vector<double>{1 + g * 1.5, 1, 1 + g * 3.5, 1 + g * 10});
  }
  {  // A truncation bootstraps from v(o_final) = 8 there.
    auto r = one_env({0, 0, 0, 0}, {0, 1, 0, 0});
    CHECK(gae_returns(r.view(), r.values.data(), g, 0.0)[1] == 1 + g * 8);
  }
  // λ = 1 on random rollouts with random ends: exactly the Monte-Carlo returns, whatever the values.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 20; ++trial) {
    Rollout r{8, 3, {}, {}, {}, {}};
    for (int i = 0; i < 24; ++i) {
      r.reward.push_back(u(rng));
      r.bootstrap.push_back(u(rng));
      r.values.push_back(u(rng));
      r.terminated[i] = u(rng) > 1.4;
      r.truncated[i] = u(rng) > 1.4;
    }
    r.last = {u(rng), u(rng), u(rng)};
    const auto mc = monte_carlo_returns(r.view(), 0.9);
    const auto gae = gae_returns(r.view(), r.values.data(), 0.9, 1.0);
    for (std::size_t i = 0; i < mc.size(); ++i) CHECK(gae[i] == Approx(mc[i]).margin(1e-12));
  }
}
