// The component registries: self-registration, duplicates, unknown names, nested specs.
#include <catch2/catch.hpp>

#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/registry.hpp"
#include "athletes/spec.hpp"
#include "athletes/world_model.hpp"

using namespace athletes;
using Catch::Matchers::Contains;

namespace registry_test {
struct Dummy : WorldModel {
  struct Config {
    int width = 3;
  };
  Dummy(const Config& c, BuildContext&) : width(c.width) {}
  int width;
  at::Tensor dynamics(const at::Tensor& x, const at::Tensor&, const Actor*) const override { return x; }
  at::Tensor reward(const at::Tensor& x, const at::Tensor&, const at::Tensor&) const override { return x; }
  at::Tensor continues(const at::Tensor& x) const override { return x; }
  Metrics update(const TransitionBuffer&, const Actor*) override { return {}; }
  void save(TensorMap&, const std::string&) const override {}
  void load(const TensorMap&, const std::string&) override {}
};
}  // namespace registry_test

TEST_CASE("every in-tree component is registered", "[registry]") {
  auto has = [](const std::vector<std::string>& names, const std::string& n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  const auto envs = registry<Environment>().names();
  for (const char* n : {"CartPole-v1", "Pendulum-v1", "Acrobot-v1", "MountainCarContinuous-v0", "Surrogate", "Switch"})
    CHECK(has(envs, n));
  CHECK(has(registry<WorldModel>().names(), "GroundTruth"));
  CHECK(registration_errors().empty());
}

TEST_CASE("a duplicate name is refused and reported", "[registry]") {
  const auto before = registration_errors().size();
  Registrar<WorldModel, registry_test::Dummy> first("RegistryTestDummy", "first.cpp");
  Registrar<WorldModel, registry_test::Dummy> second("RegistryTestDummy", "second.cpp");
  REQUIRE(registration_errors().size() == before + 1);
  CHECK_THAT(registration_errors().back(), Contains("WorldModel 'RegistryTestDummy' is registered twice") &&
                                               Contains("first.cpp") && Contains("second.cpp"));
  registration_errors().resize(before);
  typename Registry<WorldModel>::Entry e;
  e.name = "RegistryTestDummy";
  CHECK_THROWS_AS(registry<WorldModel>().add(e), DuplicateComponent);
  registry<WorldModel>().remove("RegistryTestDummy");
}

TEST_CASE("an unknown name lists the known ones with a did-you-mean", "[registry][errors]") {
  CHECK_THROWS_WITH(registry<Environment>().get("CartPol-v1"),
                    Contains("unknown Environment 'CartPol-v1'") && Contains("did you mean 'CartPole-v1'?") &&
                        Contains("known: Acrobot-v1, CartPole-v1"));
  try {
    Spec<Environment>::from_node(config::parse_yaml("type: Pendulm-v1\nnum_envs: 2\n", "spec.yaml"), "env");
    FAIL("no error");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(e.what(), Contains("spec.yaml:1:7: env.type: unknown Environment 'Pendulm-v1'") &&
                             Contains("did you mean 'Pendulum-v1'?"));
  }
}

TEST_CASE("nested specs decode the component's own config strictly", "[registry][errors]") {
  auto spec = Spec<Environment>::from_node(
      config::parse_yaml("type: Switch\nreal: {type: CartPole-v1, num_envs: 4}\nworld_model: GroundTruth\n", "s.yaml"), "env");
  CHECK(spec.type() == "Switch");
  auto round = config::emit_yaml(spec.to_node());
  CHECK_THAT(round, Contains("num_envs: 4") && Contains("type: GroundTruth") && Contains("autoreset: true"));
  auto again = Spec<Environment>::from_node(config::parse_yaml(round, "round.yaml"), "env");
  CHECK(config::emit_yaml(again.to_node()) == round);
  try {
    Spec<Environment>::from_node(config::parse_yaml("type: Switch\nreal: {type: CartPole-v1, num_env: 4}\n", "s.yaml"), "env");
    FAIL("no error");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(e.what(), Contains("s.yaml:2:27: env.real.num_env: unknown key 'num_env' in CartPole-v1 config") &&
                             Contains("did you mean 'num_envs'?"));
  }
  CHECK_THROWS_WITH(Spec<Environment>::from_node(config::parse_yaml("num_envs: 4\n", "s.yaml"), "env"),
                    Contains("missing key 'type'"));
  CHECK_THROWS_WITH(Spec<Environment>::from_node(config::parse_yaml("type: CartPole-v1\nnum_envs: 0\n", "s.yaml"), "env"),
                    Contains("env.num_envs: value 0 is out of range: expected a value in [1, 16777216]"));
}
