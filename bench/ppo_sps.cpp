// PPO training speed: env steps per wall second and per CPU second for the three PPO configs,
// with PPO's host kernels and through libtorch's autograd (agent.host_kernels=false), medians of
// `runs` runs each, one thread, no evaluation. Usage: ppo_sps [total_steps=40960] [runs=5]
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
  const std::string steps = argc > 1 ? argv[1] : "40960";
  const int runs = argc > 2 ? std::stoi(argv[2]) : 5;
  const std::string root = ATHLETES_BENCH_CONFIGS;
  std::printf("%-14s %-10s %10s %8s %13s %12s %12s %8s\n", "config", "kernels", "env steps", "CPU s", "steps/wall-s",
              "steps/CPU-s", "vs autograd", "vs SB3");
  for (const std::string name : {"ppo/cartpole", "ppo/pendulum", "ppo/acrobot"}) {
    // Host kernels and the autograd path alternate run by run, so a noisy neighbour hits both alike.
    std::vector<double> wall_rates[2], cpu_rates[2];
    for (int run = 0; run < runs; ++run)
      for (int path = 0; path < 2; ++path) {
        auto loaded = load_run(root + "/" + name + ".yaml",
                               {"runner.total_steps=" + steps, "runner.eval_episodes=0", "runner.progress_bar=false",
                                "seed=" + std::to_string(run), std::string("agent.host_kernels=") + (path == 0 ? "true" : "false")});
        Session session(loaded);
        const double c0 = cpu_now();
        const auto t0 = std::chrono::steady_clock::now();
        auto outcome = session.run(nullptr, nullptr, false);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu = cpu_now() - c0;
        wall_rates[path].push_back(outcome.summary["env_steps"] / wall);
        cpu_rates[path].push_back(outcome.summary["env_steps"] / cpu);
      }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const double host_cpu = median(cpu_rates[0]), autograd_cpu = median(cpu_rates[1]);
    for (int path = 0; path < 2; ++path) {
      const double cpu = path == 0 ? host_cpu : autograd_cpu;
      // SB3's 1.7k steps per CPU second was measured with the CartPole (rl-zoo) settings only.
      char vs_sb3[32] = "-";
      if (name == "ppo/cartpole") std::snprintf(vs_sb3, sizeof vs_sb3, "%.1fx", cpu / 1700.0);
      std::printf("%-14s %-10s %10s %8.2f %13.0f %12.0f %11.2fx %8s\n", name.c_str(), path == 0 ? "host" : "autograd",
                  steps.c_str(), std::stod(steps) / cpu, median(wall_rates[path]), cpu, cpu / autograd_cpu, vs_sb3);
    }
  }
}
