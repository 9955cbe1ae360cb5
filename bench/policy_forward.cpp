// The exported policy's forward pass (`athletes export`'s header: plain loops over constexpr
// weights) beside the same policy in Athletes at batch 1: PPO's act_deterministic on the host
// kernels and through libtorch (autograd path), for the default Pendulum policy
// (3 -> 64 -> 64 -> 1, tanh). ns per call, medians of 7 runs; the FLOP count beside.
// Usage: policy_forward [calls_per_run]
#include <ATen/ATen.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "pendulum_v1_policy.hpp"  // generated at build time by export_default_policy

using namespace athletes;
using Clock = std::chrono::steady_clock;

namespace {

template <class F>
double ns_per_call(int calls, F&& f) {
  std::vector<double> runs;
  for (int r = 0; r < 7; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i) f(i);
    runs.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / calls);
  }
  std::sort(runs.begin(), runs.end());
  return runs[3];
}

}  // namespace

int main(int argc, char** argv) {
  const int calls = argc > 1 ? std::stoi(argv[1]) : 20000;
  std::vector<float> observations(3 * 1024);
  for (std::size_t i = 0; i < observations.size(); ++i) observations[i] = static_cast<float>(((i * 7919) % 2000) / 1000.0 - 1.0);

  float sink = 0;
  const double exported = ns_per_call(calls * 10, [&](int i) {
    float a[1];
    pendulum_v1_policy::act(&observations[3 * (i % 1024)], a);
    sink += a[0];
  });
  double in_framework[2];
  for (int host = 0; host < 2; ++host) {
    const LoadedRun run = load_run(std::string(ATHLETES_BENCH_CONFIGS) + "/ppo/pendulum.yaml",
                                   {"seed=0", std::string("agent.host_kernels=") + (host ? "true" : "false")}, {});
    Session session(run);
    std::vector<at::Tensor> inputs;
    for (int k = 0; k < 1024; ++k) inputs.push_back(at::from_blob(&observations[3 * k], {1, 3}, at::kFloat).clone());
    in_framework[host] = ns_per_call(calls, [&](int i) { sink += session.agent().act_deterministic(inputs[i % 1024]).data_ptr<float>()[0]; });
  }
  const double flops = 2.0 * (3 * 64 + 64 * 64 + 64 * 1);
  std::printf("default Pendulum policy 3 -> 64 -> 64 -> 1 (tanh), batch 1, %.0f FLOP per call (checksum %g)\n", flops, sink);
  std::printf("%-44s %12s %12s\n", "forward", "ns per call", "vs exported");
  std::printf("%-44s %12.1f %12s\n", "exported header (athletes export)", exported, "1.00x");
  std::printf("%-44s %12.1f %11.1fx\n", "act_deterministic, host kernels", in_framework[1], in_framework[1] / exported);
  std::printf("%-44s %12.1f %11.1fx\n", "act_deterministic, libtorch", in_framework[0], in_framework[0] / exported);
  std::printf("exported: %.2f GFLOP/s\n", flops / exported);
}
