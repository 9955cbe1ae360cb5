// Every shipped recipe (configs/<family>/*.yaml, the config groups and experiment files aside)
// loads strictly and builds: its environment, agent and runner exist with its settings. A recipe
// that names a key its component does not have, or a combination it refuses, fails here.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>

#include "athletes/run_config.hpp"
#include "athletes/training.hpp"

using namespace athletes;

TEST_CASE("every shipped recipe loads and builds its session", "[config][recipes]") {
  const std::filesystem::path root = std::filesystem::path(ATHLETES_SOURCE_DIR) / "configs";
  const std::set<std::string> groups = {"env", "agent", "runner", "experiments"};
  std::size_t built = 0;
  for (const auto& f : std::filesystem::recursive_directory_iterator(root)) {
    if (f.path().extension() != ".yaml") continue;
    const std::string family = std::filesystem::relative(f.path(), root).begin()->string();
    if (groups.count(family)) continue;
    INFO(f.path().string());
    const LoadedRun run = load_run(f.path().string(), {});
    CHECK_NOTHROW(Session(run));
    ++built;
  }
  CHECK(built >= 38);
}

TEST_CASE("a group swapped on the command line sheds the old component's keys with ~key", "[config][recipes]") {
  // lbpo/hopper writes agent.world_model.integrator, a key of the LNNc that the MLP does not have.
  const std::string recipe = (std::filesystem::path(ATHLETES_SOURCE_DIR) / "configs/lbpo/hopper.yaml").string();
  CHECK_THROWS_WITH(load_run(recipe, {"agent/world_model=mlp"}), Catch::Matchers::Contains("unknown key 'integrator'"));
  const LoadedRun run = load_run(recipe, {"agent/world_model=mlp", "~agent.world_model.integrator"});
  CHECK_NOTHROW(Session(run));
}
