// The plugin round trip: install Athletes, build examples/custom_agent against it with
// find_package(Athletes), load the library, list and train its agent.
#include <catch2/catch.hpp>

#include "support/helpers.hpp"

using namespace athletes::testing;
using Catch::Matchers::Contains;

TEST_CASE("an out-of-tree plugin builds with find_package(Athletes), loads and trains", "[plugin][cli]") {
  const auto dir = scratch_dir("plugin");
  const std::string cmake = ATHLETES_CMAKE_COMMAND;
  auto install = run_command(cmake + " --install " + ATHLETES_BINARY_DIR + " --prefix " + (dir / "prefix").string());
  INFO(install.output);
  REQUIRE(install.exit_code == 0);
  const std::string example = std::string(ATHLETES_SOURCE_DIR) + "/examples/custom_agent";
  auto configure = run_command(cmake + " -S " + example + " -B " + (dir / "build").string() +
                               " -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=" + (dir / "prefix").string());
  INFO(configure.output);
  REQUIRE(configure.exit_code == 0);
  auto build = run_command(cmake + " --build " + (dir / "build").string());
  INFO(build.output);
  REQUIRE(build.exit_code == 0);
  const auto lib = dir / "build" / "libsimple_ppo.so";
  REQUIRE(std::filesystem::exists(lib));

  auto list = run_command(cli() + " --plugin " + lib.string() + " list Agent");
  CHECK(list.exit_code == 0);
  CHECK_THAT(list.output, Contains("SimplePPO") && Contains("num_iters") && Contains("PPO"));
  // Without the plugin the name is unknown: plugins load only from paths the user gave.
  auto without = run_command(cli() + " config " + example + "/cartpole.yaml ~plugins");
  CHECK(without.exit_code == 2);
  CHECK_THAT(without.output, Contains("unknown Agent 'SimplePPO'"));

  // `plugins:` in a config, relative to the config file.
  write_text(dir / "run.yaml", "plugins: [build/libsimple_ppo.so]\nseed: 1\nenv: {type: CartPole-v1, num_envs: 4}\n"
                               "agent: {type: SimplePPO}\n"
                               "runner: {type: OnPolicy, rollout_steps: 16, total_steps: 2048, report_every: 512, eval_episodes: 2}\n");
  auto train = run_command(cli() + " train " + (dir / "run.yaml").string() + " --run-dir " + (dir / "run").string());
  INFO(train.output);
  CHECK(train.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "run" / "summary.json"));
  // A plugin that registers a name already taken is refused with a clear message.
  auto twice = run_command(cli() + " --plugin " + lib.string() + " --plugin " + lib.string() + " list Agent");
  CHECK(twice.exit_code == 0);  // the same file twice is loaded once
}
