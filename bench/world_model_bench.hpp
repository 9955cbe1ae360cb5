#pragma once
// What the world-model benches (world_model_step, world_model_predict) share: CPU milliseconds
// (getrusage: a loaded machine changes them less than wall time), and an environment with 2,048
// random transitions and the build context for its world models and agents.
#include <sys/resource.h>

#include <memory>
#include <string>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/run_config.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/random_transitions.hpp"

namespace athletes::bench {

inline double cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1e3 * static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-3 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct WorldModelBench {
  BuildContext ctx;  // with the environment's spec and physics
  std::shared_ptr<Environment> env;
  TransitionBuffer buffer;  // 64 × 32 random transitions
};

/// One thread, the environment `id` with 32 sub-environments, its random transitions.
inline WorldModelBench world_model_bench(const std::string& id) {
  apply_thread_count(1);
  WorldModelBench b;
  b.ctx.logger = logger();
  b.env = Spec<Environment>::from_node(config::parse_yaml("{type: " + id + ", num_envs: 32}", "<bench>"), "env").build(b.ctx);
  b.buffer.append(random_transitions(*b.env, 64, 1));
  b.ctx.env = std::make_shared<EnvironmentSpec>(b.env->spec());
  b.ctx.physics = physics_of(*b.env);
  return b;
}

}  // namespace athletes::bench
