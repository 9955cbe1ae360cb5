// One forward + backward (to the input and the parameters) of PPO's networks as Dreaming runs
// them — a 2 × 64 tanh MLP on 1,024 imagined rows — through torch::nn's modules (ATen ops and
// autograd nodes, OpenBLAS's products) and through host_mlp (host_mlp_function.hpp: HostMlp as
// one autograd function). CPU-ms per call, medians of 5 batches of 200 calls, alternating.
// Usage: host_mlp [rows=1024]
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "athletes/numerics/host_mlp_function.hpp"
#include "athletes/run_config.hpp"
#include "gemm_rate.hpp"

using namespace athletes;

int main(int argc, char** argv) {
  apply_thread_count(1);
  const std::int64_t rows = argc > 1 ? std::stoll(argv[1]) : 1024;
  torch::manual_seed(0);
  for (const std::int64_t inputs : {3, 4}) {  // Pendulum's actor (3 observations), its critic (+ the action)
    torch::nn::Sequential net(torch::nn::Linear(inputs, 64), torch::nn::Tanh(), torch::nn::Linear(64, 64), torch::nn::Tanh(),
                              torch::nn::Linear(64, 1));
    MlpJetLayers layers{{}, {}, Activation::tanh, 0.01};
    for (const auto& m : net->children())
      if (const auto linear = std::dynamic_pointer_cast<torch::nn::LinearImpl>(m)) {
        layers.weights.push_back(linear->weight);
        layers.biases.push_back(linear->bias);
      }
    const at::Tensor x = torch::randn({rows, inputs}).requires_grad_();
    auto call = [&](bool host) {
      const at::Tensor y = host ? host_mlp(x, layers) : net->forward(x);
      y.sum().backward();
    };
    std::vector<double> ms[2];
    for (int run = 0; run < 6; ++run)
      for (int host = 0; host < 2; ++host) {
        const double t0 = bench::process_cpu_seconds();
        for (int i = 0; i < 200; ++i) call(host != 0);
        if (run > 0) ms[host].push_back((bench::process_cpu_seconds() - t0) / 200 * 1e3);  // run 0 warms up
      }
    for (auto& v : ms) std::sort(v.begin(), v.end());
    std::printf("%lld rows, %lld → 64 → 64 → 1 tanh: modules %.3f CPU-ms, host_mlp %.3f CPU-ms (%.1fx)\n",
                static_cast<long long>(rows), static_cast<long long>(inputs), ms[0][2], ms[1][2], ms[0][2] / ms[1][2]);
  }
  return 0;
}
