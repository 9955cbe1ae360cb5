#pragma once
// Builds registered world models from YAML snippets for an environment, as an agent would.
#include <memory>
#include <string>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/spec.hpp"
#include "athletes/world_model.hpp"
#include "worlds/ground_truth/ground_truth.hpp"

namespace athletes::testing {

inline std::unique_ptr<WorldModel> make_model(const std::string& yaml, const Environment& env, std::uint64_t seed = 0) {
  BuildContext ctx;
  ctx.logger = logger();
  ctx.seed = seed;
  ctx.env = std::make_shared<EnvironmentSpec>(env.spec());
  ctx.physics = physics_of(env);
  return Spec<WorldModel>::from_node(config::parse_yaml(yaml, "<test>"), "world_model").build(ctx);
}

/// The environment's own equations, heads and all, for a test to change one part of: a model
/// whose errors are known. Nothing to fit or store.
class AlteredTruth : public WorldModel {
 public:
  explicit AlteredTruth(std::shared_ptr<const Physics> physics)
      : truth_(physics), n_(static_cast<std::int64_t>(physics->coordinates().size())) {}
  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override { return truth_.dynamics(x, u, actor); }
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& n) const override { return truth_.reward(x, u, n); }
  at::Tensor continues(const at::Tensor& x_next) const override { return truth_.continues(x_next); }
  Metrics update(const TransitionBuffer&, const Actor*) override { return {}; }
  void save(TensorMap&, const std::string&) const override {}
  void load(const TensorMap&, const std::string&) override {}

 protected:
  GroundTruth truth_;
  std::int64_t n_;  // generalised coordinates: x = (q, q̇) has 2n entries
};

}  // namespace athletes::testing
