#pragma once
// Builds registered world models from YAML snippets for an environment, as an agent would.
#include <memory>
#include <string>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/spec.hpp"
#include "athletes/world_model.hpp"

namespace athletes::testing {

inline std::unique_ptr<WorldModel> make_model(const std::string& yaml, const Environment& env, std::uint64_t seed = 0) {
  BuildContext ctx;
  ctx.logger = logger();
  ctx.seed = seed;
  ctx.env = std::make_shared<EnvironmentSpec>(env.spec());
  ctx.physics = physics_of(env);
  return Spec<WorldModel>::from_node(config::parse_yaml(yaml, "<test>"), "world_model").build(ctx);
}

}  // namespace athletes::testing
