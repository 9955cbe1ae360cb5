// CPU time of one world-model SGD step (dynamics, reward and continue heads) as a Dyna agent
// runs it, for any environment and world-model config: a PPO agent's actor is handed over (full
// mode differentiates through it), the data is 64 × 32 random transitions. CPU seconds
// (getrusage) are printed, not wall time, so a loaded machine changes the figures less; medians
// of 3 updates of 20 steps each (the config's training.num_sgd_iters is set to 20, or N). The
// agent is PPO's defaults, or --agent's config (`{type: PPO, host_kernels: false}`: the actor's
// jets through autograd). Usage:
//   world_model_step [--steps N] [--agent YAML] ENV YAML [YAML...]
//   world_model_step Acrobot-v1 "{type: LNNc, mode: full, architecture: mlp, hidden: [256, 256]}"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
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

int main(int argc, char** argv) {
  int steps = 20;
  std::string agent_yaml = "{type: PPO}";
  while (argc >= 3 && (std::string(argv[1]) == "--steps" || std::string(argv[1]) == "--agent")) {
    if (std::string(argv[1]) == "--steps") steps = std::atoi(argv[2]);
    else agent_yaml = argv[2];
    argv += 2;
    argc -= 2;
  }
  if (argc < 3 || steps <= 0) {
    std::fprintf(stderr, "usage: world_model_step [--steps N] [--agent YAML] ENV YAML [YAML...]\n");
    return 2;
  }
  bench::WorldModelBench setup = bench::world_model_bench(argv[1]);
  BuildContext& ctx = setup.ctx;
  const TransitionBuffer& buffer = setup.buffer;
  auto agent = Spec<Agent>::from_node(config::parse_yaml(agent_yaml, "<agent>"), "agent").build(ctx);
  for (int i = 2; i < argc; ++i) {
    auto node = config::parse_yaml(argv[i], "<argument>");
    config::apply_override(node, "++training.num_sgd_iters=" + std::to_string(steps));  // what is divided by
    auto model = Spec<WorldModel>::from_node(node, "world_model").build(ctx);
    // The first update fits the normalisation and orients the Lagrangian: not timed.
    model->update(buffer, agent->actor());
    std::vector<double> per_step;
    for (int r = 0; r < 3; ++r) {
      const double c0 = cpu_ms();
      model->update(buffer, agent->actor());
      per_step.push_back((cpu_ms() - c0) / steps);
    }
    std::sort(per_step.begin(), per_step.end());
    std::printf("%8.2f CPU-ms per SGD step  %s\n", per_step[1], argv[i]);
  }
  return 0;
}
