// `athletes export`: a trained policy as a self-contained C++17 header, built into
// examples/deploy without libtorch, acting exactly as `athletes eval` does on the same episodes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "athletes/tools/policy_export.hpp"
#include "support/helpers.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

std::vector<std::vector<double>> read_rows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) row.push_back(std::stod(c));
    rows.push_back(row);
  }
  // By episode, then step (eval writes a batched step at a time, deploy an episode at a time).
  std::sort(rows.begin(), rows.end());
  return rows;
}

double mean_return(const std::string& output) {
  const auto at = output.rfind("return ");
  REQUIRE(at != std::string::npos);
  return std::stod(output.substr(at + 7));
}

}  // namespace

TEST_CASE("an exported policy acts in the torch-free deploy example exactly as athletes eval", "[export][cli]") {
  const std::string source = ATHLETES_SOURCE_DIR;
  for (const std::string env : {"cartpole", "pendulum"}) {
    CAPTURE(env);
    auto dir = scratch_dir("export-" + env);
    // A briefly trained policy: a run of a recipe, short.
    auto train = run_command(cli() + " train " + source + "/configs/ppo/" + env + ".yaml runner.total_steps=4096 " +
                             "runner.report_every=2048 runner.eval_episodes=0 --run-dir " + (dir / "run").string());
    REQUIRE(train.exit_code == 0);
    auto exported = run_command(cli() + " export " + (dir / "run").string() + " -o " + (dir / "policy").string());
    INFO(exported.output);
    REQUIRE(exported.exit_code == 0);
    const std::string name = env == "cartpole" ? "cartpole_v1_policy" : "pendulum_v1_policy";
    const auto header = dir / "policy" / (name + ".hpp");
    REQUIRE(std::filesystem::exists(header));
    REQUIRE(std::filesystem::exists(dir / "policy" / "README.md"));
    // Built as a user would, with CMake, and nothing of libtorch on its include or link line.
    auto configure = run_command(std::string(ATHLETES_CMAKE_COMMAND) + " -S " + source + "/examples/deploy -B " +
                                 (dir / "build").string() + " -DPOLICY_HEADER=" + header.string());
    INFO(configure.output);
    REQUIRE(configure.exit_code == 0);
    auto build = run_command(std::string(ATHLETES_CMAKE_COMMAND) + " --build " + (dir / "build").string() + " --verbose");
    INFO(build.output);
    REQUIRE(build.exit_code == 0);
    CHECK(build.output.find("torch") == std::string::npos);
    const int episodes = 3;
    const std::string seed = "4242";
    auto deployed = run_command((dir / "build" / "deploy").string() + " " + std::to_string(episodes) + " " + seed + " " +
                                (dir / "deploy.csv").string());
    INFO(deployed.output);
    REQUIRE(deployed.exit_code == 0);
    auto evaluated = run_command(cli() + " eval " + (dir / "run").string() + " --episodes " + std::to_string(episodes) +
                                 " --seed " + seed + " --actions " + (dir / "eval.csv").string());
    INFO(evaluated.output);
    REQUIRE(evaluated.exit_code == 0);
    const auto want = read_rows(dir / "eval.csv"), got = read_rows(dir / "deploy.csv");
    REQUIRE(got.size() == want.size());
    REQUIRE(want.size() >= 3 * 9);  // every step of every episode
    double worst = 0;
    for (std::size_t r = 0; r < want.size(); ++r) {
      REQUIRE(got[r].size() == want[r].size());
      CHECK(got[r][0] == want[r][0]);  // episode
      CHECK(got[r][1] == want[r][1]);  // step
      worst = std::max(worst, std::abs(got[r][2] - want[r][2]));
    }
    if (env == "cartpole") CHECK(worst == 0.0);  // discrete: identical
    else CHECK(worst <= 1e-5);                   // continuous: the float32 sums' order differs
    CHECK(mean_return(deployed.output) == Approx(mean_return(evaluated.output)).epsilon(1e-4));
  }
}

TEST_CASE("a policy that cannot be written is refused with the reason", "[export]") {
  DensePolicy p;
  p.environment = "CartPole-v1";
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::Contains("no layers"));
  p.layers.push_back({2, 2, {1.0f, 0.0f, 0.0f, NAN}, {0.0f, 0.0f}});
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::Contains("not finite"));
  p.layers[0].weight[3] = 1.0f;
  p.layers.push_back({3, 1, {1.0f, 1.0f, 1.0f}, {0.0f}});
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::Contains("previous layer"));
  p.layers.pop_back();
  p.output = DensePolicy::Output::clipped_mean;
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::Contains("action box"));
  p.low = {-1.0f, -1.0f};
  p.high = {1.0f, 1.0f};
  CHECK_NOTHROW(validate(p));
  const std::string header = policy_header(p, "tiny", "test");
  CHECK_THAT(header, Catch::Matchers::Contains("inline void act(const float* observation, float* action)"));
  // Every float is written so that it reads back exactly.
  CHECK_THAT(header, Catch::Matchers::Contains("1.0f"));
}
