// PPO training speed: env steps per wall second and per CPU second for the three PPO configs
// (median of 3 runs, one thread, no evaluation). Usage: ppo_sps [total_steps]
// Reference (this machine, issue 4): Stable-Baselines3 with rl-zoo's CartPole settings
// (8 envs, n_steps 32, batch 256, 20 epochs) ran 1.7k env steps per CPU second, CleanRL 4.2k.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "athletes/run_config.hpp"
#include "athletes/training.hpp"

using namespace athletes;

namespace {
double cpu_now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

int main(int argc, char** argv) {
  const std::string steps = argc > 1 ? argv[1] : "20480";
  const std::string root = ATHLETES_BENCH_CONFIGS;
  std::printf("%-22s %12s %14s %14s %10s\n", "config", "env steps", "steps/wall-s", "steps/CPU-s", "vs SB3");
  for (const std::string name : {"ppo/cartpole", "ppo/pendulum", "ppo/acrobot"}) {
    std::vector<double> wall_rates, cpu_rates;
    for (int run = 0; run < 3; ++run) {
      auto loaded = load_run(root + "/" + name + ".yaml",
                             {"runner.total_steps=" + steps, "runner.eval_episodes=0", "runner.progress_bar=false",
                              "seed=" + std::to_string(run)});
      Session session(loaded);
      const double c0 = cpu_now();
      const auto t0 = std::chrono::steady_clock::now();
      auto outcome = session.run(nullptr, nullptr, false);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu = cpu_now() - c0;
      wall_rates.push_back(outcome.summary["env_steps"] / wall);
      cpu_rates.push_back(outcome.summary["env_steps"] / cpu);
    }
    std::sort(wall_rates.begin(), wall_rates.end());
    std::sort(cpu_rates.begin(), cpu_rates.end());
    std::printf("%-22s %12s %14.0f %14.0f %9.1fx\n", name.c_str(), steps.c_str(), wall_rates[1], cpu_rates[1],
                name == "ppo/cartpole" ? cpu_rates[1] / 1700.0 : 0.0);
  }
}
