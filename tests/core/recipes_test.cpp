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
