// SAC training speed at rl-zoo's Pendulum settings (configs/sac/pendulum.yaml: 2 × 256 ReLU
// networks, batch 256, one gradient step per real step, one environment), env steps per CPU
// second, median of `runs` runs of `steps` steps each, one thread, no evaluation.
// Usage: sac_sps [steps=3000] [runs=3]
// Beside it: the products' FLOPs per step counted from the networks' widths, the rate those would
// allow at at::mm's rate on the networks' shape measured now (the FLOP bound), and SB3's SAC with
// the same settings — bench/python/sb3_sac_pendulum.py, run now where SB3 is installed; else
// the figure recorded on this machine on 2026-12-22 (issue #39: 88 steps per CPU second), labelled.
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "athletes/numerics/host_gemm.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "gemm_rate.hpp"
#include "peer_figures.hpp"

using namespace athletes;

namespace {
constexpr double kRecordedStableBaselines3 = 88;  // env steps per CPU second: see the header

// Multiply-adds of one forward pass of a dense network with these widths, per sample.
double forward_macs(const std::vector<std::int64_t>& widths) {
  double m = 0;
  for (std::size_t i = 0; i + 1 < widths.size(); ++i) m += static_cast<double>(widths[i] * widths[i + 1]);
  return m;
}

// Per gradient step and sample, the passes SAC makes (sac.cpp's gradient_step): the actor forward
// at o and at o'; the two target critics at o'; the two critics at (o, a), backward (weights and
// input: twice a forward); the two critics at (o, ã) and back to ã (twice), the actor backward
// (weights and, except the first layer, the input: about twice).
double macs_per_sample(std::int64_t obs, std::int64_t act, std::int64_t hidden) {
  const double actor = forward_macs({obs, hidden, hidden, 2 * act}), critic = forward_macs({obs + act, hidden, hidden, 1});
  return 2 * actor + 2 * critic + 2 * 3 * critic + 2 * 3 * critic + 2 * actor;
}
}  // namespace

int main(int argc, char** argv) try {
  const std::string steps = argc > 1 ? argv[1] : "3000";
  const int runs = argc > 2 ? std::stoi(argv[2]) : 3;
  double sb3 = kRecordedStableBaselines3;
  std::string sb3_label = "recorded 2026-12-22 (issue #39, this machine), not installed here";
  if (bench::python_has("stable_baselines3"))
    if (auto out = bench::run_script(bench::python() + " " ATHLETES_BENCH_SOURCE "/bench/python/sb3_sac_pendulum.py " + steps + " " +
                                     std::to_string(runs)))
      if (auto rate = bench::number_after(*out, "SB3", "steps/CPU-s ")) {
        sb3 = *rate;
        sb3_label = "measured now (bench/python/sb3_sac_pendulum.py)";
      }
  std::vector<double> cpu_rates, wall_rates;
  for (int run = 0; run < runs; ++run) {
    auto loaded = load_run(std::string(ATHLETES_BENCH_CONFIGS) + "/sac/pendulum.yaml",
                           {"runner.total_steps=" + steps, "runner.eval_episodes=0", "runner.progress_bar=false", "seed=" + std::to_string(run)});
    Session session(loaded);
    const double c0 = bench::process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    auto outcome = session.run(nullptr, nullptr, false);
    wall_rates.push_back(outcome.summary["env_steps"] / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpu_rates.push_back(outcome.summary["env_steps"] / (bench::process_cpu_seconds() - c0));
  }
  std::sort(cpu_rates.begin(), cpu_rates.end());
  std::sort(wall_rates.begin(), wall_rates.end());
  const double ours = cpu_rates[cpu_rates.size() / 2];
  // The hidden layer's product [256, 256] × [256, 256] dominates: at::mm's rate on it bounds the step.
  auto a = torch::randn({256, 256}), b = torch::randn({256, 256});
  at::Tensor c = at::mm(a, b);
  const double mm = bench::gflops_of(256, 256, 256, [&] { at::mm_out(c, a, b); });
  const double flop = 2 * 256 * macs_per_sample(3, 1, 256);
  const double host = bench::host_gemm_gflops(host_gemm_kernel(), 256, 256, 256);
  std::printf("SAC, Pendulum-v1, rl-zoo settings (2 x 256 ReLU, batch 256, one gradient step per env step), one thread\n");
  std::printf("  ours: %.0f env steps per CPU second (median of %d runs of %s steps; range %.0f-%.0f), %.0f per wall second\n", ours, runs,
              steps.c_str(), cpu_rates.front(), cpu_rates.back(), wall_rates[wall_rates.size() / 2]);
  std::printf("  SB3:  %.0f env steps per CPU second, %s: ours %.2fx\n", sb3, sb3_label.c_str(), ours / sb3);
  std::printf("  products: %.3f GFLOP per step; at at::mm's rate on [256,256]x[256,256] now (%.1f GFLOP/s) the bound is %.0f steps\n"
              "  per CPU second: ours at %.0f%% of it (%.2fx the bound)\n",
              flop / 1e9, mm, mm * 1e9 / flop, 100 * ours / (mm * 1e9 / flop), (mm * 1e9 / flop) / ours);
  std::printf("  at host_gemm's rate (%s kernel, %.1f GFLOP/s; what host kernels would run on) the bound is %.0f: ours %.2fx below it\n",
              std::string(host_gemm_kernel_name(host_gemm_kernel())).c_str(), host, host * 1e9 / flop, (host * 1e9 / flop) / ours);
} catch (const std::exception& e) {
  std::fprintf(stderr, "sac_sps: %s\nusage: sac_sps [ENV_STEPS (default 3000)] [RUNS (default 3)]\n", e.what());
  return 2;
}
