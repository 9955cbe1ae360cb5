// SIGINT inside a long model-based update: the run stops within about a second, the checkpoint
// holds the state before the update, and the resumed run equals one never interrupted.
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>

#include "support/helpers.hpp"
#include "support/run_files.hpp"

using namespace athletes::testing;
using Catch::Matchers::Contains;

TEST_CASE("SIGINT inside a long update stops the run within a second; the resumed run equals an uninterrupted one",
          "[runner][interrupt][resume]") {
  const auto base = scratch_dir("interrupt-update");
  // LBPO on Pendulum: each update (world model, real and planning PPO with dreaming) takes seconds.
  const std::string config = std::string(ATHLETES_SOURCE_DIR) + "/configs/lbpo/pendulum.yaml";
  const std::string args = " runner.total_steps=3072 runner.report_every=1024 runner.eval_episodes=2 runner.progress_bar=false ";
  auto whole = run_command(cli() + " train " + config + args + " --run-dir " + (base / "whole").string());
  INFO(whole.output);
  REQUIRE(whole.exit_code == 0);
  REQUIRE(metrics_without_timing(base / "whole").size() == 3);

  const auto dir = base / "cut";
  auto started = run_command(cli() + " train " + config + args + " --run-dir " + dir.string() + " > " +
                             (base / "cut.log").string() + " 2>&1 & echo $!");
  const int pid = std::stoi(started.output);
  // The first report (1024 steps) comes just before the first update, which then runs for seconds.
  for (int i = 0; i < 3000 && metrics_without_timing(dir).size() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(metrics_without_timing(dir).size() == 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // well inside the update
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  // Ended: gone, or a zombie (the shell that started it has left, so nobody here reaps it).
  auto running = [&] {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string pid_field, name, state;
    return static_cast<bool>(stat >> pid_field >> name >> state) && state != "Z";
  };
  while (running() && std::chrono::steady_clock::now() - signalled < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  const std::string log = read(base / "cut.log");
  INFO(log);
  CHECK_THAT(log, Contains("interrupted inside an update"));
  CHECK(seconds < 1.0);
  // Nothing of the interrupted update was reported.
  CHECK(metrics_without_timing(dir).size() == 1);

  auto resumed = run_command(cli() + " train --resume " + dir.string());
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(metrics_without_timing(dir) == metrics_without_timing(base / "whole"));
}
