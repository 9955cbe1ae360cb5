// Environment steps per second, one thread, for num_envs 1, 32 and 1024 (median of 5 runs).
// Usage: env_steps [seconds_per_run]
#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"

using namespace athletes;

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 0.4;
  apply_thread_count(1);
  const std::vector<std::string> ids = {"CartPole-v1", "Pendulum-v1", "Acrobot-v1", "MountainCarContinuous-v0"};
  const std::vector<std::int64_t> sizes = {1, 32, 1024};
  std::printf("%-26s %10s %16s %16s\n", "environment", "num_envs", "steps/s (median)", "ns per env step");
  for (const auto& id : ids) {
    for (auto B : sizes) {
      auto spec = Spec<Environment>::from_node(
          config::parse_yaml("{type: " + id + ", num_envs: " + std::to_string(B) + "}", "<bench>"), "env");
      BuildContext ctx;
      auto env = spec.build(ctx);
      env->reset(0);
      // A pool of pre-drawn actions: the loop measures the environment, not the action sampler.
      auto g = at::make_generator<at::CPUGeneratorImpl>(0);
      std::vector<at::Tensor> pool;
      for (int k = 0; k < 64; ++k)
        pool.push_back(env->spec().action_space.is_discrete()
                           ? at::randint(env->spec().action_space.n, {B}, g, at::kLong)
                           : (at::rand({B, 1}, g) * 4 - 2).to(at::kFloat));
      std::vector<double> rates;
      for (int run = 0; run < 5; ++run) {
        std::int64_t steps = 0;
        const auto start = std::chrono::steady_clock::now();
        double elapsed = 0;
        while (elapsed < seconds) {
          for (int k = 0; k < 64; ++k) env->step(pool[k]);
          steps += 64 * B;
          elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        rates.push_back(static_cast<double>(steps) / elapsed);
      }
      std::sort(rates.begin(), rates.end());
      std::printf("%-26s %10lld %16.3g %16.1f\n", id.c_str(), static_cast<long long>(B), rates[2], 1e9 / rates[2]);
    }
  }
}
