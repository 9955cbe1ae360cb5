#pragma once
// Builds registered environments from YAML snippets, as a config would.
#include <memory>
#include <string>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/spec.hpp"

namespace athletes::testing {

inline std::unique_ptr<Environment> make_env(const std::string& yaml) {
  auto spec = Spec<Environment>::from_node(config::parse_yaml(yaml, "<test>"), "env");
  BuildContext ctx;
  ctx.logger = logger();
  return spec.build(ctx);
}

inline std::string golden(const std::string& file) { return std::string(ATHLETES_TEST_DATA) + "/golden/" + file; }

struct EnvCase {
  std::string id;
  std::string tag;  // golden file tag
};

inline const std::vector<EnvCase>& classic_envs() {
  static const std::vector<EnvCase> all = {{"CartPole-v1", "cartpole"},
                                           {"Pendulum-v1", "pendulum"},
                                           {"Acrobot-v1", "acrobot"},
                                           {"MountainCarContinuous-v0", "mountaincarcontinuous"}};
  return all;
}

}  // namespace athletes::testing
