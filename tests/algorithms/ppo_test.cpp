// PPO and the OnPolicy runner: learning, returns, checkpoints, resume exactness, signals.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>
#include <thread>

#include "athletes/agent.hpp"
#include "athletes/csv.hpp"
#include "athletes/environment.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/tensor_map.hpp"
#include "athletes/training.hpp"
#include "support/helpers.hpp"
#include "support/csv.hpp"
#include "support/run_files.hpp"
#include "support/training.hpp"

using namespace athletes;
using namespace athletes::testing;
using Catch::Matchers::Contains;

namespace {

std::string config_path(const std::string& name) { return std::string(ATHLETES_SOURCE_DIR) + "/configs/" + name; }


}  // namespace

TEST_CASE("PPO solves CartPole with a fixed seed (CI-sized)", "[ppo][learning]") {
  auto run = load_run(config_path("ppo/cartpole.yaml"), {"seed=0", "runner.stop_at_eval_return=475"});
  Session session(run);
  auto outcome = session.run(nullptr, nullptr, false);
  INFO("eval " << outcome.summary["eval_return_mean"] << " after " << outcome.summary["env_steps"] << " steps");
  CHECK(outcome.summary["eval_return_mean"] >= 475);
  CHECK(outcome.summary["env_steps"] < 100000);  // stopped by reaching 475, not by the budget
}

TEST_CASE("a train run writes config, metrics, events, checkpoints and summary", "[ppo][runner]") {
  auto dir = scratch_dir("train-run") / "run";
  auto r = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                       " runner.total_steps=8192 runner.report_every=2048 --run-dir " + dir.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* f : {"config.yaml", "metrics.csv", "events.jsonl", "train.log", "summary.json"})
    CHECK(std::filesystem::exists(dir / f));
  CHECK_THAT(read(dir / "summary.json"), Contains("\"env_steps\": 8192") && Contains("eval_return_mean") &&
                                             Contains("eval_return_std") && Contains("wall_seconds"));
  CHECK_THAT(read(dir / "config.yaml"), Contains("total_steps: 8192") && Contains("type: PPO") && Contains("gamma: 0.98"));
  CHECK(metrics_without_timing(dir).size() == 4);
  // The saved config is complete: it runs again as it is.
  CHECK(run_command(cli() + " config " + (dir / "config.yaml").string()).exit_code == 0);
  int checkpoints = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir / "checkpoints")) checkpoints += is_step_checkpoint(f.path());
  CHECK(checkpoints >= 1);
  CHECK(checkpoints <= 3);
  CHECK(std::filesystem::exists(dir / "checkpoints" / "best.ckpt"));
  // The curve is named after the run, its label printed as written (no subscripts for "_").
  CHECK_THAT(read(dir / "learning_curve.gp"), Contains("PPO on CartPole-v1, seed 0") && Contains("noenhanced"));
}

TEST_CASE("a run with a single evaluation draws its curve without gnuplot warnings", "[runner][plot]") {
  auto dir = scratch_dir("one-eval") / "run";
  auto r = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                       " runner.total_steps=2048 runner.report_every=2048 runner.eval_every=100000 --run-dir " + dir.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "learning_curve.png"));
  CHECK_THAT(r.output, !Contains("Warning") && !Contains("empty x range"));
}

TEST_CASE("best.ckpt holds the best evaluation's state; eval, render and export take --checkpoint best|last|FILE",
          "[ppo][runner][best]") {
  auto dir = scratch_dir("best-run") / "run";
  // Every evaluation is beside a step checkpoint of the same state, and all of them are kept.
  auto r = run_command(cli() + " train " + config_path("ppo/pendulum.yaml") +
                       " runner.total_steps=8192 runner.report_every=1024 runner.checkpoint_every=1024 "
                       "runner.keep_checkpoints=100 --run-dir " + dir.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The best evaluation in the metrics is the summary's and best.ckpt's.
  const CsvTable rows = read_csv((dir / "metrics.csv").string());
  double best = -INFINITY, best_steps = -1;
  for (std::size_t i = 0; i < rows.rows.size(); ++i)
    if (rows.num(i, "eval_return_mean") > best) best = rows.num(i, "eval_return_mean"), best_steps = rows.num(i, "env_steps");
  // The final evaluation (of the same last policy, other episodes) may be the best too.
  const std::string summary = read(dir / "summary.json");
  auto number_after = [&](const std::string& key) {
    const auto at = summary.find("\"" + key + "\": ");
    REQUIRE(at != std::string::npos);
    return std::stod(summary.substr(at + key.size() + 4));
  };
  if (number_after("eval_return_mean") > best) best = number_after("eval_return_mean"), best_steps = 8192;
  CHECK(number_after("best_eval_return_mean") == Approx(best).epsilon(1e-9));
  CHECK(number_after("best_eval_env_steps") == best_steps);
  const TensorMap kept = load_checkpoint(dir / "checkpoints" / "best.ckpt");
  CHECK(kept.at("runner.best.mean").item<double>() == Approx(best).epsilon(1e-9));
  CHECK(kept.at("runner.env_steps").item<double>() == best_steps);
  char name[64];
  std::snprintf(name, sizeof name, "step-%012lld.ckpt", static_cast<long long>(best_steps));
  const TensorMap at_step = load_checkpoint(dir / "checkpoints" / name);
  for (const auto& [key, t] : kept)
    if (key.rfind("agent.", 0) == 0) {
      INFO(key);
      CHECK(at::equal(t, at_step.at(key)));
    }
  // The commands load what they are told to: best.ckpt's policy evaluates as its step's file
  // does, and otherwise than a checkpoint of other parameters; a wrong choice is refused by name.
  std::string first;
  for (const auto& f : std::filesystem::directory_iterator(dir / "checkpoints")) {
    if (!is_step_checkpoint(f.path())) continue;
    const TensorMap other = load_checkpoint(f.path());
    if (!at::equal(other.at("agent.actor.net.0.weight"), kept.at("agent.actor.net.0.weight"))) first = f.path().string();
  }
  REQUIRE_FALSE(first.empty());  // some policy of the run differs from the best (else the comparison says nothing)
  auto eval_best = run_command(cli() + " eval " + dir.string() + " --checkpoint best --episodes 3");
  auto eval_step = run_command(cli() + " eval " + dir.string() + " --checkpoint " + (dir / "checkpoints" / name).string() + " --episodes 3");
  auto eval_first = run_command(cli() + " eval " + dir.string() + " --checkpoint " + first + " --episodes 3");
  auto eval_last = run_command(cli() + " eval " + dir.string() + " --episodes 3");
  for (const auto* e : {&eval_best, &eval_step, &eval_first, &eval_last}) {
    INFO(e->output);
    REQUIRE(e->exit_code == 0);
  }
  auto returned = [](const std::string& out) { return out.substr(out.find("return "), out.find(" over") - out.find("return ")); };
  CHECK_THAT(eval_best.output, Contains("(best.ckpt)"));
  CHECK_THAT(eval_last.output, Contains("step-000000008192.ckpt"));  // last: the default
  CHECK(returned(eval_best.output) == returned(eval_step.output));
  CHECK(returned(eval_best.output) != returned(eval_first.output));
  auto bad = run_command(cli() + " eval " + dir.string() + " --checkpoint nowhere.ckpt");
  CHECK(bad.exit_code != 0);
  CHECK_THAT(bad.output, Contains("nowhere.ckpt") && Contains("best, last"));
  CHECK(run_command(cli() + " export " + dir.string() + " --checkpoint best -o " + (dir / "exported").string()).exit_code == 0);
}

TEST_CASE("an interrupted run resumes to exactly the metrics of an uninterrupted one", "[ppo][runner][resume]") {
  auto base = scratch_dir("resume");
  const std::string args = " runner.total_steps=40960 runner.report_every=2048 runner.checkpoint_every=1000000 ";
  auto whole = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") + args + " --run-dir " + (base / "whole").string());
  REQUIRE(whole.exit_code == 0);
  // Interrupt a second run with SIGINT once it has reported a few times.
  const auto dir = base / "cut";
  const std::string cmd = cli() + " train " + config_path("ppo/cartpole.yaml") + args + " --run-dir " + dir.string() +
                          " > " + (base / "cut.log").string() + " 2>&1 & echo $!";
  auto started = run_command(cmd);
  const int pid = std::stoi(started.output);
  // (Up to a minute, so that a heavily loaded machine's slower reports still come first; this
  // waited 12 s before, and the test failed once beside seven other jobs, passing alone.)
  for (int i = 0; i < 3000 && metrics_without_timing(dir).size() < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // Part-way into the next report interval: updates and finished episodes since the last report
  // must survive the checkpoint too.
  std::this_thread::sleep_for(std::chrono::milliseconds(170));
  ::kill(pid, SIGINT);
  for (int i = 0; i < 1000 && ::kill(pid, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  INFO(read(base / "cut.log"));
  CHECK_THAT(read(base / "cut.log"), Contains("interrupted"));
  const auto rows_before = metrics_without_timing(dir).size();
  CHECK(rows_before < metrics_without_timing(base / "whole").size());
  auto resumed = run_command(cli() + " train --resume " + dir.string());
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(metrics_without_timing(dir) == metrics_without_timing(base / "whole"));
}

TEST_CASE("a finished run resumed with a larger budget gives the metrics of the longer run", "[ppo][runner][resume]") {
  auto base = scratch_dir("resume-longer");
  const std::string cartpole = config_path("ppo/cartpole.yaml");
  auto longer = run_command(cli() + " train " + cartpole + " runner.total_steps=8192 runner.report_every=1024 --run-dir " + (base / "long").string());
  REQUIRE(longer.exit_code == 0);
  const auto dir = base / "short";
  auto shorter = run_command(cli() + " train " + cartpole + " runner.total_steps=4096 runner.report_every=1024 --run-dir " + dir.string());
  REQUIRE(shorter.exit_code == 0);
  // What the run learns with cannot change on resume: refused by name, nothing written.
  auto refused = run_command(cli() + " train --resume " + dir.string() + " agent.lr_actor=0.1");
  CHECK(refused.exit_code == 2);
  CHECK_THAT(refused.output, Contains("agent.lr_actor=0.1") && Contains("runner.total_steps"));
  CHECK_FALSE(std::filesystem::exists(dir / "config_history"));
  auto resumed = run_command(cli() + " train --resume " + dir.string() + " runner.total_steps=8192");
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(metrics_without_timing(dir) == metrics_without_timing(base / "long"));
  CHECK_THAT(read(dir / "config.yaml"), Contains("total_steps: 8192"));
  CHECK_THAT(read(dir / "config_history" / "1.yaml"), Contains("total_steps: 4096"));
  CHECK_THAT(read(dir / "events.jsonl"), Contains("config_changed") && Contains("runner.total_steps=8192"));
  CHECK_THAT(read(dir / "summary.json"), Contains("\"env_steps\": 8192"));
}

TEST_CASE("a resumed run's summary counts the seconds of every process that ran it", "[ppo][runner][resume][cost]") {
  const auto dir = scratch_dir("resume-cost") / "run";
  const std::string cartpole = config_path("ppo/cartpole.yaml");
  auto first = run_command(cli() + " train " + cartpole + " runner.total_steps=20480 runner.report_every=2048 --run-dir " + dir.string());
  REQUIRE(first.exit_code == 0);
  const double first_cpu = summary_number(dir, "cpu_seconds");
  const double first_wall = summary_number(dir, "wall_seconds");
  REQUIRE(first_cpu > 0);
  const TensorMap last = load_checkpoint(dir / "checkpoints" / "step-000000020480.ckpt");
  CHECK(last.at("runner.cost.cpu_seconds").item<double>() == Approx(first_cpu).epsilon(0.05));
  // One more report's worth: a twentieth of the first process's work. Counting this process alone
  // (the cost the summary gave before) would come to far less than the first's.
  auto resumed = run_command(cli() + " train --resume " + dir.string() + " runner.total_steps=21504");
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(summary_number(dir, "cpu_seconds") >= first_cpu);
  CHECK(summary_number(dir, "wall_seconds") >= first_wall);
}

TEST_CASE("a torn newest checkpoint is skipped on resume: the run goes on from the previous one", "[runner][checkpoint][resume]") {
  auto dir = scratch_dir("torn-resume") / "run";
  auto whole = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                           " runner.total_steps=8192 runner.report_every=2048 --run-dir " + dir.string());
  REQUIRE(whole.exit_code == 0);
  const auto finished = metrics_without_timing(dir);
  // The newest (the final state's) cut in half, as a full disk or a lost machine leaves it.
  const auto newest = RunDirectory(dir, true).latest_checkpoint();
  REQUIRE(newest.filename() == "step-000000008192.ckpt");
  const std::string bytes = read(newest);
  write_text(newest, bytes.substr(0, bytes.size() / 2));
  auto resumed = run_command(cli() + " train --resume " + dir.string());
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK_THAT(resumed.output, Contains("skipping step-000000008192.ckpt") && Contains("truncated"));
  CHECK_THAT(resumed.output, Contains("resumed from") && Contains("step-000000006144.ckpt"));
  CHECK(metrics_without_timing(dir) == finished);  // the last report redone, the same numbers
  CHECK(load_checkpoint(newest).count("agent.actor.net.0.weight") == 1);  // written whole again
}

TEST_CASE("checkpoints are atomic and a torn one is refused", "[runner][checkpoint]") {
  auto dir = scratch_dir("atomic");
  TensorMap m{{"a", at::arange(10)}, {"b", at::ones({2, 3}, at::kDouble)}};
  save_tensor_map(m, dir / "x.ckpt");
  CHECK_FALSE(std::filesystem::exists(dir / "x.ckpt.tmp"));
  auto back = load_tensor_map(dir / "x.ckpt");
  CHECK(at::equal(back.at("a"), m.at("a")));
  CHECK(at::equal(back.at("b"), m.at("b")));
  // A torn write (what a kill during a plain write would leave) is detected, not half-loaded.
  auto bytes = read(dir / "x.ckpt");
  write_text(dir / "torn.ckpt", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_WITH(load_tensor_map(dir / "torn.ckpt"), Contains("unreadable"));
  // A checkpoint of another layout (before the runner owned the rollout: no `checkpoint_format`)
  // is refused by name, not half-loaded.
  CHECK_THROWS_WITH(load_checkpoint(dir / "x.ckpt"), Contains("checkpoint format 1") && Contains("this one reads 2"));
  m["checkpoint_format"] = at::scalar_tensor(kCheckpointFormat, at::kLong);
  save_tensor_map(m, dir / "current.ckpt");
  CHECK(load_checkpoint(dir / "current.ckpt").count("a"));
  bytes[bytes.size() - 3] ^= 0x40;
  write_text(dir / "flipped.ckpt", bytes);
  CHECK_THROWS_WITH(load_tensor_map(dir / "flipped.ckpt"), Contains("checksum"));
}

TEST_CASE("train with several seeds runs one process per seed and aggregates the curves", "[ppo][runner][seeds]") {
  auto dir = scratch_dir("seeds") / "multi";
  auto r = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                       " runner.total_steps=4096 runner.report_every=2048 --seeds 3,4 --run-dir " + dir.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "seed-3" / "summary.json"));
  CHECK(std::filesystem::exists(dir / "seed-4" / "summary.json"));
  CHECK_THAT(read(dir / "seed-4" / "config.yaml"), Contains("seed: 4"));
  auto aggregate = read(dir / "aggregate.csv");
  CHECK_THAT(aggregate, Contains("env_steps,seeds,eval_return_mean,eval_return_std") && Contains("4096,2,"));
}

TEST_CASE("Proximal's num_minibatches splits any batch into that many SGD steps per iteration", "[ppo][minibatches]") {
  // CartPole: 8 envs × 32 steps = 256 rows; 3 minibatches of 85 (the remainder is left out) × 2 iterations.
  auto run = load_run(config_path("ppo/cartpole.yaml"),
                      {"runner.total_steps=512", "runner.report_every=256", "runner.eval_episodes=0", "runner.progress_bar=false",
                       "agent.updaters.0.batch_size=all", "agent.updaters.0.num_minibatches=3", "agent.updaters.0.num_sgd_iters=2"});
  Session session(run);
  const auto dir = scratch_dir("minibatches");
  RunDirectory rd(dir / "run", false);
  session.run(&rd, nullptr, false);
  CHECK_THAT(read(dir / "run" / "metrics.csv"), Contains("sgd_steps"));
  std::ifstream in(dir / "run" / "metrics.csv");
  std::string header, row, line;
  std::getline(in, header);
  while (std::getline(in, line)) row = line;  // the last report follows an update
  auto cols = split_csv_line(header), cells = split_csv_line(row);
  const auto at = std::find(cols.begin(), cols.end(), "sgd_steps") - cols.begin();
  REQUIRE(at < static_cast<std::ptrdiff_t>(cells.size()));
  CHECK(std::stod(cells[static_cast<std::size_t>(at)]) == 6);
  // Both at once is refused before anything runs.
  auto bad = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                         " agent.updaters.0.batch_size=64 agent.updaters.0.num_minibatches=3 --run-dir " + (dir / "bad").string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Contains("batch_size or num_minibatches") && Contains("agent.updaters.0.num_minibatches") &&
                             Contains("line"));
  CHECK_FALSE(std::filesystem::exists(dir / "bad" / "metrics.csv"));
}

TEST_CASE("the critic regresses standardised returns (Alg. 9) or, if asked, raw ones", "[ppo][returns]") {
  for (const bool standardize : {true, false}) {
    auto run = load_run(config_path("ppo/cartpole.yaml"),
                        {"runner.total_steps=512", "runner.eval_episodes=0", "runner.progress_bar=false",
                         std::string("agent.standardize_returns=") + (standardize ? "true" : "false")});
    Session session(run);
    const Metrics metrics = train_updates(session, run, 1).front();
    // The batch's standard deviation (≈ 1.1 here) against the fixed unit scale.
    if (standardize) CHECK(metrics.at("return_scale") != Approx(1.0).margin(0.02));
    else CHECK(metrics.at("return_scale") == 1.0);
  }
}

TEST_CASE("a report row averages every update since the last report, and sums their times", "[ppo][runner][report]") {
  // CartPole: 256 steps per update; reports every 768 steps hold three updates each.
  auto run = load_run(config_path("ppo/cartpole.yaml"),
                      {"runner.total_steps=2304", "runner.report_every=768", "runner.eval_episodes=0", "runner.progress_bar=false"});
  Session session(run);
  const auto dir = scratch_dir("report-window");
  RunDirectory rd(dir / "run", false);
  session.run(&rd, nullptr, false);
  std::ifstream in(dir / "run" / "metrics.csv");
  std::string header, line;
  std::getline(in, header);
  const auto cols = split_csv_line(header);
  auto col = [&](const std::string& name) { return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin()); };
  int rows = 0;
  while (std::getline(in, line)) {
    const auto cells = split_csv_line(line);
    ++rows;
    INFO("row " << rows << ": " << line);
    REQUIRE(col("updates") < cells.size());
    // The first window's first update has no previous reply yet: the agent updates at 256, 512
    // (and 768 is the reply that completes the third rollout), so count what the rows say.
    const double updates = std::stod(cells[col("updates")]);
    CHECK(updates >= 2);
    CHECK(std::stod(cells[col("sgd_steps")]) == 20);  // a mean over the window, not a sum
    CHECK(std::stod(cells[col("time.Proximal")]) > 0);
  }
  CHECK(rows == 3);
}

TEST_CASE("Proximal with update_actor false fits the critic and leaves the actor to other updaters", "[ppo][proximal]") {
  auto run = load_run(config_path("ppo/cartpole.yaml"), {"runner.total_steps=512", "runner.eval_episodes=0", "runner.progress_bar=false",
                                                          "agent.updaters.0.update_actor=false"});
  Session session(run);
  TensorMap before, after;
  session.agent().save(before, "");
  train_updates(session, run, 2);
  session.agent().save(after, "");
  int actor = 0, critic = 0;
  for (const auto& [key, value] : before) {
    if (!value.is_floating_point() || !after.count(key) || key.find("optimizer") != std::string::npos) continue;
    if (key.find("actor") != std::string::npos) {
      CHECK(after.at(key).equal(value));  // untouched
      ++actor;
    } else if (key.find("critic") != std::string::npos) {
      critic += !after.at(key).equal(value);
    }
  }
  CHECK(actor > 0);
  CHECK(critic > 0);  // the critic did learn
  auto neither = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                             " agent.updaters.0.update_actor=false agent.updaters.0.update_critic=false --run-dir " +
                             (scratch_dir("neither") / "run").string());
  CHECK(neither.exit_code == 2);
  CHECK_THAT(neither.output, Contains("updates neither"));
}

TEST_CASE("lr_schedule scales PPO's rates by the run's progress; at its end the networks stop moving", "[ppo][schedule]") {
  auto factor_at = [](const std::vector<std::string>& overrides, double progress) {
    std::vector<std::string> all{"runner.total_steps=512", "runner.eval_episodes=0", "runner.progress_bar=false"};
    all.insert(all.end(), overrides.begin(), overrides.end());
    auto run = load_run(config_path("ppo/cartpole.yaml"), all);
    Session session(run);
    UpdateContext context;
    context.progress = progress;
    const Metrics m = train_updates(session, run, 1, 0, nullptr, context).front();
    return m.count("lr_factor") ? m.at("lr_factor") : -1.0;
  };
  CHECK(factor_at({"agent.lr_schedule=linear"}, 0.25) == Approx(0.75));
  CHECK(factor_at({"agent.lr_schedule=cosine"}, 0.25) == Approx(0.5 * (1 + std::cos(M_PI / 4))));
  CHECK(factor_at({"agent.lr_schedule=linear", "agent.lr_min_fraction=0.2"}, 0.5) == Approx(0.6));
  CHECK(factor_at({}, 0.5) == -1.0);  // constant: the rates as configured, nothing to report

  // At the run's end (progress 1, no floor) an update moves neither network.
  auto run = load_run(config_path("ppo/cartpole.yaml"), {"runner.total_steps=512", "runner.eval_episodes=0", "runner.progress_bar=false",
                                                          "agent.lr_schedule=linear"});
  Session session(run);
  TensorMap before, after;
  session.agent().save(before, "");
  UpdateContext done;
  done.progress = 1.0;
  train_updates(session, run, 2, 0, nullptr, done);
  session.agent().save(after, "");
  int compared = 0;
  for (const auto& [key, value] : before) {
    if (!value.is_floating_point() || !after.count(key) || key.find("optimizer") != std::string::npos) continue;
    if (key.find("actor") == std::string::npos && key.find("critic") == std::string::npos) continue;
    INFO(key);
    CHECK(after.at(key).equal(value));
    ++compared;
  }
  CHECK(compared > 0);

  // One schedule at a time, refused before anything runs.
  const auto dir = scratch_dir("lr-schedule") / "bad";
  auto bad = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") +
                         " agent.lr_schedule=linear agent.cosine_restart_period=10 --run-dir " + dir.string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Contains("agent.lr_schedule") && Contains("cosine_restart_period"));
  CHECK_FALSE(std::filesystem::exists(dir / "metrics.csv"));
  // A cycle of no updates (it would never end) is refused too.
  auto empty = run_command(cli() + " train " + config_path("ppo/cartpole.yaml") + " agent.cosine_restart_period=0 --run-dir " +
                           (dir.parent_path() / "empty").string());
  CHECK(empty.exit_code == 2);
  CHECK_THAT(empty.output, Contains("agent.cosine_restart_period") && Contains("at least 1"));
}

TEST_CASE("the runner tells every update how far the run has come, through Dyna to its agent", "[ppo][schedule][runner]") {
  // Dyna-MLP on CartPole: 8 × 32 = 256 real steps an update, at 256, 512 and 768 of 1,024; each
  // report row (every 256 steps) holds the update made 256 steps before it, real and planned.
  auto run = load_run(config_path("dyna/mlp_cartpole.yaml"),
                      {"runner.total_steps=1024", "runner.report_every=256", "runner.eval_episodes=0", "runner.progress_bar=false",
                       "agent.num_planning_steps=16", "agent.world_model.training.num_sgd_iters=5",
                       "agent.model_free_agent.lr_schedule=linear"});
  Session session(run);
  const auto dir = scratch_dir("progress-dyna");
  RunDirectory rd(dir / "run", false);
  session.run(&rd, nullptr, false);
  const CsvTable t = read_csv((dir / "run" / "metrics.csv").string());
  auto cell_of = [&](std::size_t r, const std::string& name) {  // a trailing empty cell is not in the row
    const std::size_t c = t.col(name);
    return c < t.rows[r].size() ? t.rows[r][c] : std::string();
  };
  int checked = 0, planned_rows = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const std::string cell = cell_of(r, "model_free_agent.lr_factor");
    if (cell.empty()) continue;
    const double steps = t.num(r, "env_steps");
    INFO("row at " << steps << " env steps");
    CHECK(std::stod(cell) == Approx(1.0 - (steps - 256) / 1024));
    const std::string planned = cell_of(r, "model_free_agent.planning.lr_factor");
    if (!planned.empty()) {  // (the planning gate may skip an iteration)
      CHECK(std::stod(planned) == Approx(1.0 - (steps - 256) / 1024));
      ++planned_rows;
    }
    ++checked;
  }
  CHECK(checked == 3);
  CHECK(planned_rows >= 1);
}
