// What a user of a long run sees: inside a long update, the world model's fit, the planning
// rollout and the dreaming update log their progress every runner.progress_interval seconds, and
// every report's line says where its wall time went (the runner's phases, the agent's split).
#include <catch2/catch.hpp>

#include <string>

#include "support/helpers.hpp"
#include "support/run_files.hpp"

using namespace athletes::testing;
using Catch::Contains;

namespace {
std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }

std::string lbpo_run(const std::filesystem::path& dir, const std::string& interval) {
  auto r = run_command(cli() + " train " + config_path("lbpo/pendulum.yaml") +
                       " runner.total_steps=2048 runner.report_every=1024 runner.eval_episodes=1 runner.progress_bar=false"
                       " agent.num_planning_steps=16 agent.world_model.training.num_sgd_iters=4"
                       " agent.model_free_agent.updaters.1.num_sgd_iters=2 runner.progress_interval=" + interval +
                       " --run-dir " + dir.string());
  REQUIRE(r.exit_code == 0);
  return read(dir / "train.log");
}
}  // namespace

TEST_CASE("a long update logs its progress and each report says where its time went", "[runner][progress]") {
  const auto base = scratch_dir("progress");
  const std::string log = lbpo_run(base / "every-step", "0");
  INFO(log);
  CHECK_THAT(log, Contains("world-model fit: 3 of 4 SGD steps") && Contains("planning: 15 of 16 imagined steps") &&
                      Contains("dreaming: 2 of 2 iterations"));
  // The report's line: the runner's phases, then Dyna's split of its update.
  CHECK_THAT(log, Contains(" time update ") && Contains(" collect ") && Contains(" evaluate ") &&
                      Contains("(update: planning_rollout ") && Contains("world_update "));
  CHECK_THAT(read(base / "every-step" / "metrics.csv"), Contains("runner.time.update") && Contains("runner.time.collect"));
  // Work that ends within the interval logs nothing.
  const std::string quiet = lbpo_run(base / "quiet", "1000");
  CHECK_THAT(quiet, !Contains("dreaming: ") && !Contains("world-model fit: ") && !Contains("planning: "));
}
