// CPU time of a world model's predictions as dreaming and planning use them, for any environment
// and world-model config: a planning step (no gradient, 32 rows, Dyna's planning_batch_size)
// and a dreaming step (1,024 rows, Dreaming's batch: the prediction, then the backward of a
// functional of x' to the actor's parameters and to x). A PPO agent's actor is handed over, with
// its jets on the host kernels and on the jet ops (`host_kernels: false`) side by side. The model
// is fitted for 50 SGD steps to 2,048 random transitions first. CPU milliseconds (getrusage),
// medians of 5 repetitions of 20 calls each. Usage:
//   world_model_predict ENV YAML [YAML...]
//   world_model_predict Pendulum-v1 "{type: LNNc, mode: full, hidden: [64, 64], num_lagrangians: 1000, polynomial_degree: 2}"
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/compose.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "world_model_bench.hpp"

using namespace athletes;
using athletes::bench::cpu_ms;

namespace {


// Median over 5 repetitions of the CPU-ms per call of `f`, 20 calls each.
double median_ms(const std::function<void()>& f) {
  f();  // warm-up: first allocations
  std::vector<double> per_call;
  for (int r = 0; r < 5; ++r) {
    const double c0 = cpu_ms();
    for (int i = 0; i < 20; ++i) f();
    per_call.push_back((cpu_ms() - c0) / 20);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: world_model_predict ENV YAML [YAML...]\n");
    return 2;
  }
  bench::WorldModelBench setup = bench::world_model_bench(argv[1]);
  BuildContext& ctx = setup.ctx;
  const TransitionBuffer& buffer = setup.buffer;
  auto host_agent = Spec<Agent>::from_node(config::parse_yaml("{type: PPO}", "<bench>"), "agent").build(ctx);
  auto aten_agent = Spec<Agent>::from_node(config::parse_yaml("{type: PPO, host_kernels: false}", "<bench>"), "agent").build(ctx);
  const Transitions all = buffer.all();
  const at::Tensor planning_x = all.x.narrow(0, 0, 32), planning_u = all.u.narrow(0, 0, 32);
  const at::Tensor dreaming_x = all.x.narrow(0, 0, 1024), dreaming_u = all.u.narrow(0, 0, 1024);
  std::printf("CPU-ms per call (median of 5 x 20); planning: 32 rows, no gradient; dreaming: 1,024 rows, forward + backward\n");
  std::printf("%-10s %10s %10s %10s %10s  %s\n", "", "plan host", "plan ATen", "dream host", "dream ATen", "world model");
  for (int i = 2; i < argc; ++i) {
    auto node = config::parse_yaml(argv[i], "<argument>");
    config::apply_override(node, "++training.num_sgd_iters=50");
    auto model = Spec<WorldModel>::from_node(node, "world_model").build(ctx);
    model->update(buffer, host_agent->actor());
    const at::Tensor weights = at::randn({1024, all.x.size(1)}, at::kDouble);
    auto plan = [&](const Agent& agent) {
      return median_ms([&] {
        torch::NoGradGuard no_grad;
        model->dynamics(planning_x, planning_u, agent.actor());
      });
    };
    auto dream = [&](const Agent& agent) {
      return median_ms([&] {
        const at::Tensor x = dreaming_x.clone().requires_grad_(true);
        const at::Tensor x_next = model->dynamics(x, dreaming_u, agent.actor()).to(at::kDouble);
        (x_next * weights).nan_to_num(0.0, 0.0, 0.0).sum().backward();
      });
    };
    std::printf("%-10s %10.3f %10.3f %10.3f %10.3f  %s\n", argv[1], plan(*host_agent), plan(*aten_agent), dream(*host_agent),
                dream(*aten_agent), argv[i]);
  }
  return 0;
}
