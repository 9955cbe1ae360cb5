// The `athletes` command: config printing, listing, and bad input that runs nothing.
#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

#include "support/helpers.hpp"

using namespace athletes::testing;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("athletes list prints every component with its fields", "[cli]") {
  auto r = run_command(cli() + " list Environment");
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("CartPole-v1") && Contains("num_envs") && Contains("int64 in [1, 16777216]") &&
                           Contains("one of {gymnasium, generalized}"));
  CHECK(run_command(cli() + " list Agnt").exit_code == 2);
  CHECK(run_command(cli() + " --help").exit_code == 0);
  CHECK(run_command(cli() + " train --help").exit_code == 0);
  CHECK(run_command(cli() + " frobnicate").exit_code == 2);
}

TEST_CASE("a bad config exits with 2, names the place and creates no run directory", "[cli][errors]") {
  auto dir = scratch_dir("cli-bad");
  struct Case {
    std::string text;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"env: {type: CartPole-v1, num_envs: 2}\nagent: {type: NoSuchAgent}\n", "unknown Agent 'NoSuchAgent'"},
      {"env: {type: CartPole-v1, num_envz: 2}\n", "env.num_envz: unknown key 'num_envz'"},
      {"env: {type: CartPole-v1}\nseed: -3\n", "seed: expected a non-negative integer"},
      {"env: {type: CartPole-v1}\nthreads: 0\n", "threads: value 0 is out of range"},
      {"env: {type: CartPole-v1}\ndevice: quantum\n", "device: 'quantum' is not a torch device"},
      {"env: [unclosed\n", "malformed YAML"},
      {"env:\n\ttype: CartPole-v1\n", "tab"},
      {"", "empty"},
      {"env: {type: CartPole-v1}\nenv: {type: Pendulum-v1}\n", "duplicate key 'env'"},
      {"plugins: [/nonexistent/libx.so]\n", "plugins.0: plugin '/nonexistent/libx.so': no such file"},

  };
  int k = 0;
  for (const auto& c : cases) {
    CAPTURE(c.text);
    auto file = dir / ("bad" + std::to_string(k++) + ".yaml");
    write_text(file, c.text);
    auto run_dir = dir / ("run" + std::to_string(k));
    auto r = run_command(cli() + " train " + file.string() + " --run-dir " + run_dir.string());
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains(file.string()) && Contains(c.expect));
    CHECK_FALSE(std::filesystem::exists(run_dir));
  }
  auto r = run_command(cli() + " config " + (dir / "bad1.yaml").string());
  CHECK(r.exit_code == 2);
  auto o = run_command(cli() + " config " + (dir / "bad0.yaml").string() + " env.num_envs=[1");
  CHECK(o.exit_code == 2);
}

TEST_CASE("athletes config prints the resolved tree with defaults and overrides", "[cli][compose]") {
  auto dir = scratch_dir("cli-config");
  write_text(dir / "configs/env/cartpole.yaml", "type: CartPole-v1\nnum_envs: 8\n");
  write_text(dir / "configs/env/pendulum.yaml", "type: Pendulum-v1\n");
  write_text(dir / "configs/run.yaml",
             "defaults:\n  - env: cartpole\nagent: {type: PPO}\n");
  auto r = run_command(cli() + " config " + (dir / "configs/run.yaml").string() + " env=pendulum env.max_episode_steps=9 seed=4");
  INFO(r.output);
  CHECK_THAT(r.output, Contains("type: Pendulum-v1") && Contains("max_episode_steps: 9") && Contains("seed: 4") &&
                           Contains("threads: 1") && Contains("device: cpu"));
}

TEST_CASE("athletes plot draws one labelled curve per group; a --seeds directory stands for its runs", "[cli][plot]") {
  const auto dir = scratch_dir("plot");
  auto metrics = [&](const std::filesystem::path& run, double offset) {
    write_text(run / "metrics.csv", "env_steps,return_mean,eval_return_mean\n1000,-900," + std::to_string(-800 + offset) +
                                        "\n2000,-500," + std::to_string(-300 + offset) + "\n");
  };
  metrics(dir / "ppo" / "seed-0", 0);
  metrics(dir / "ppo" / "seed-1", 40);
  metrics(dir / "lbpo-s0", 100);
  const auto out = dir / "curves.svg";
  auto r = run_command(cli() + " plot PPO=" + (dir / "ppo").string() + " LBPO=" + (dir / "lbpo-s0").string() + " --threshold -200 --max-steps 3000 -o " +
                       out.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string svg = [&] {
    std::ifstream in(out);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  CHECK_THAT(svg, Contains("PPO (2 runs") && Contains("LBPO (1 run,") && Contains("target -200"));
  CHECK_THAT(svg, Contains("> 3000<"));  // the x axis's last tick
  // The group's mean at 2000 steps is (-300 + -260) / 2.
  std::ifstream data(dir / "curves.0.dat");
  std::string first, second;
  std::getline(data, first);
  std::getline(data, second);
  CHECK_THAT(second, StartsWith("2000 -280"));

  auto bad = run_command(cli() + " plot " + (dir / "nothing").string() + " -o " + out.string());
  CHECK(bad.exit_code == 2);
  std::filesystem::create_directories(dir / "empty");
  bad = run_command(cli() + " plot " + (dir / "empty").string() + " -o " + out.string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Contains("neither metrics.csv nor seed-*/metrics.csv"));
}

TEST_CASE("a config with several mistakes reports every one of them, each at its place", "[cli][errors]") {
  auto dir = scratch_dir("cli-many");
  write_text(dir / "many.yaml",
             "seed: 0\n"
             "env: {type: CartPole-v1, num_envs: many}\n"  // line 2: not an integer
             "agent:\n"
             "  type: PPO\n"
             "  lr_actr: 1.0e-3\n"  // line 5: unknown key
             "  updaters: [{type: Proximal, clip_eps: -1}]\n"  // line 6: out of range
             "runner: {type: OnPolicy, total_steps: 1000, rollout_steps: 0}\n");  // line 7: out of range
  auto r = run_command(cli() + " train " + (dir / "many.yaml").string() + " --run-dir " + (dir / "run").string());
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("many.yaml:2") && Contains("env.num_envs"));
  CHECK_THAT(r.output, Contains("many.yaml:5") && Contains("agent.lr_actr") && Contains("did you mean 'lr_actor'"));
  CHECK_THAT(r.output, Contains("many.yaml:6") && Contains("agent.updaters.0.clip_eps"));
  CHECK_THAT(r.output, Contains("many.yaml:7") && Contains("runner.rollout_steps"));
  CHECK_THAT(r.output, Contains("4 mistakes"));
  // Overrides are checked together with the files they change.
  auto o = run_command(cli() + " config ppo/cartpole agent.gamma=2 runner.total_steps=0 agent.updaters.0.clip_eps=-1");
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.output, Contains("agent.gamma") && Contains("runner.total_steps") && Contains("clip_eps") && Contains("3 mistakes"));
  CHECK_FALSE(std::filesystem::exists(dir / "run"));
  // `athletes list` shows a nested config struct's fields, not `{...}`.
  auto listed = run_command(cli() + " list Agent Dyna");
  CHECK_THAT(listed.output, Contains("borrow.reward") && Contains("borrow.termination"));
}
