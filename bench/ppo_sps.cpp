// PPO training speed: env steps per wall second and per CPU second for the three PPO configs,
// with PPO's host kernels and through libtorch's autograd (agent.host_kernels=false), medians of
// `runs` runs each, one thread, no evaluation. Usage: ppo_sps [total_steps=40960] [runs=5]
// The "vs SB3" column divides by Stable-Baselines3's PPO with rl-zoo's CartPole settings (8 envs,
// n_steps 32, batch 256, 20 epochs, one thread): bench/python/sb3_ppo_cartpole.py, run now
// where SB3 is installed; else the figure recorded on this machine on 2026-12-22 (issue #38:
// 6.4–6.6k env steps per CPU second), labelled so.
// Beside it, for CartPole: the matrix-product FLOPs per env step and the rate they would allow at
// host_gemm's rate measured in this run on the networks' shape — the FLOP bound.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "athletes/numerics/host_gemm.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "gemm_rate.hpp"
#include "peer_figures.hpp"

using namespace athletes;

constexpr double kRecordedStableBaselines3 = 6500;  // env steps per CPU second: see the header

namespace {
double cpu_now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
// Multiply-adds per env step of PPO with 2 × 64 actor and critic at rl-zoo's CartPole settings:
// every rollout row is a sample in each of the 20 epochs (forward, then the backward's two
// products per layer, one for the first layer whose input needs no gradient), plus the acting
// forward pass of both networks.
double cartpole_multiply_adds_per_step() {
  const double actor = 4 * 64 + 64 * 64 + 64 * 2, critic = 4 * 64 + 64 * 64 + 64 * 1;
  const double first = 4 * 64 * 2;  // the first layers' products, skipped in the input gradient
  const double per_sample = 3 * (actor + critic) - first;
  return 20 * per_sample + (actor + critic);
}

// GFLOP/s of at::mm on an [m, k] × [k, n] product, float32, one thread (median of 5).
double sgemm_gflops(std::int64_t m, std::int64_t k, std::int64_t n) {
  auto a = torch::randn({m, k}), b = torch::randn({k, n});
  at::Tensor c = at::mm(a, b);
  std::vector<double> rates;
  for (int run = 0; run < 5; ++run) {
    const int reps = std::max<int>(2, static_cast<int>(1e9 / (2.0 * m * k * n)));
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) at::mm_out(c, a, b);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rates.push_back(2.0 * m * k * n * reps / s / 1e9);
  }
  std::sort(rates.begin(), rates.end());
  return rates[2];
}

}  // namespace

int main(int argc, char** argv) try {
  const std::string steps = argc > 1 ? argv[1] : "40960";
  const int runs = argc > 2 ? std::stoi(argv[2]) : 5;
  const std::string root = ATHLETES_BENCH_CONFIGS;
  double sb3 = kRecordedStableBaselines3;
  std::string sb3_label = "recorded 2026-12-22 (issue #38, this machine), not installed here";
  if (bench::python_has("stable_baselines3"))
    if (auto out = bench::run_script(bench::python() + " " ATHLETES_BENCH_SOURCE "/bench/python/sb3_ppo_cartpole.py " + steps + " 3"))
      if (auto rate = bench::number_after(*out, "SB3", "steps/CPU-s ")) {
        sb3 = *rate;
        sb3_label = "measured now (bench/python/sb3_ppo_cartpole.py)";
      }
  std::printf("SB3's PPO on CartPole: %.0f env steps per CPU second, %s\n", sb3, sb3_label.c_str());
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
      // SB3's figure was measured with the CartPole (rl-zoo) settings only.
      char vs_sb3[32] = "-";
      if (name == "ppo/cartpole") std::snprintf(vs_sb3, sizeof vs_sb3, "%.1fx", cpu / sb3);
      std::printf("%-14s %-10s %10s %8.2f %13.0f %12.0f %11.2fx %8s\n", name.c_str(), path == 0 ? "host" : "autograd",
                  steps.c_str(), std::stod(steps) / cpu, median(wall_rates[path]), cpu, cpu / autograd_cpu, vs_sb3);
    }
    if (name == "ppo/cartpole") {
      // The host kernels' products run on host_gemm: its rate on the networks' shape is the bound.
      const double flop = 2 * cartpole_multiply_adds_per_step();
      const double rate = bench::host_gemm_gflops(host_gemm_kernel(), 256, 64, 64), mm = sgemm_gflops(256, 64, 64);
      const double large = sgemm_gflops(1024, 1024, 1024);
      std::printf("  CartPole: %.2f MFLOP of products per env step; at host_gemm's rate (%s kernel) measured now on\n"
                  "  [256,64]x[64,64] (%.1f GFLOP/s; at::mm/OpenBLAS %.1f) the FLOP bound is %.0f env steps per CPU second\n"
                  "  (host kernels reach %.0f%% of it; 20x SB3 = %.0f); at at::mm's rate on 1024^3 (%.1f GFLOP/s) it would be %.0f\n",
                  flop / 1e6, std::string(host_gemm_kernel_name(host_gemm_kernel())).c_str(), rate, mm, rate * 1e9 / flop,
                  100 * host_cpu / (rate * 1e9 / flop), 20 * sb3, large, large * 1e9 / flop);
    }
  }
} catch (const std::exception& e) {
  std::fprintf(stderr, "ppo_sps: %s\nusage: ppo_sps [ENV_STEPS (default 40960)] [RUNS (default 5)]\n", e.what());
  return 2;
}
