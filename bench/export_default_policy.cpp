// Writes the default Pendulum policy (configs/ppo/pendulum.yaml, freshly initialised with seed 0:
// 3 -> 64 -> 64 -> 1, tanh) as `athletes export` would, for bench/policy_forward (the forward's
// cost does not depend on the weights' values).
// Usage: export_default_policy OUT.hpp
#include <fstream>
#include <iostream>

#include "athletes/agent.hpp"
#include "athletes/tools/policy_export.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"

using namespace athletes;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: export_default_policy OUT.hpp\n";
    return 2;
  }
  const LoadedRun run = load_run(std::string(ATHLETES_BENCH_CONFIGS) + "/ppo/pendulum.yaml", {"seed=0"}, {});
  Session session(run);
  std::ofstream(argv[1]) << policy_header(session.agent().dense_policy(), "pendulum_v1_policy",
                                          "configs/ppo/pendulum.yaml (initial weights, seed 0)");
  return 0;
}
