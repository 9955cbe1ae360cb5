// athletes experiment: a 2 × 2 × 2 grid run, interrupted and resumed (the report then equals an
// uninterrupted run's), its summary equal to numbers recomputed here from the run directories,
// the same report under MPI with 2 and 3 ranks (every run started once), and bad files refused
// before anything runs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>

#include "athletes/csv.hpp"
#include "support/helpers.hpp"

using namespace athletes::testing;

namespace {

const char* kGrid = R"(title: A CI grid
description: Two PPO variants on two environments, two seeds.
environments:
  - {name: pendulum, threshold: -1100}
  - {name: cartpole, threshold: 150}
arms:
  - {name: PPO, recipe: "ppo/{env}"}
  - {name: PPO-lr3e-3, recipe: "ppo/{env}", overrides: [agent.lr_actor=3.0e-3]}
seeds: [0, 1]
overrides: [runner.report_every=2048, runner.eval_episodes=2, runner.checkpoint_every=4096]
sizes:
  - {name: ci, overrides: [runner.total_steps=81920, runner.report_every=8192]}
claims:
  - {id: "T", statement: "A larger actor learning rate learns faster", arm: PPO-lr3e-3, against: [PPO]}
)";

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The report without its cost section (seconds differ from one execution to the next).
std::string comparable_report(const std::filesystem::path& dir) {
  const std::string text = read_file(dir / "REPORT.md");
  return text.substr(0, text.find("## Cost"));
}

std::string comparable_summary(const std::filesystem::path& dir) {  // the CSV without its two time columns
  std::stringstream in(read_file(dir / "summary.csv")), out;
  for (std::string line; std::getline(in, line);) {
    auto cells = athletes::split_csv_line(line);
    cells.resize(cells.size() - 2);
    for (const auto& c : cells) out << c << ",";
    out << "\n";
  }
  return out.str();
}

struct Recomputed {
  int reached = 0, seeds = 0, held = 0;  // held: the last evaluation at the threshold
  std::string median;
  double mean_final = 0;
};

// Steps to threshold and final return of every seed, straight from metrics.csv.
Recomputed recompute(const std::filesystem::path& runs, double threshold) {
  std::vector<double> steps, finals;
  for (const auto& seed : std::filesystem::directory_iterator(runs)) {
    if (!seed.is_directory()) continue;
    std::ifstream csv(seed.path() / "metrics.csv");
    std::string line;
    std::getline(csv, line);
    const auto header = athletes::split_csv_line(line);
    const auto s = std::find(header.begin(), header.end(), "env_steps") - header.begin();
    const auto e = std::find(header.begin(), header.end(), "eval_return_mean") - header.begin();
    double first = std::numeric_limits<double>::infinity(), last = NAN;
    while (std::getline(csv, line)) {
      const auto cells = athletes::split_csv_line(line);
      if (cells[e].empty()) continue;
      last = std::stod(cells[e]);
      if (std::isinf(first) && last >= threshold) first = std::stod(cells[s]);
    }
    steps.push_back(first);
    finals.push_back(last);
  }
  Recomputed r;
  r.seeds = static_cast<int>(steps.size());
  for (double x : steps) r.reached += !std::isinf(x);
  std::sort(steps.begin(), steps.end());
  const std::size_t n = steps.size();
  const double m = n % 2 ? steps[n / 2] : (std::isinf(steps[n / 2]) ? steps[n / 2] : 0.5 * (steps[n / 2 - 1] + steps[n / 2]));
  r.median = std::isinf(m) ? "never" : std::to_string(static_cast<long long>(std::llround(m)));
  for (double f : finals) r.mean_final += f / static_cast<double>(n);
  for (double f : finals) r.held += f >= threshold;
  return r;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("an experiment runs its grid, resumes after an interrupt and reports what its runs measured", "[experiment][cli]") {
  const auto dir = scratch_dir("experiment");
  write_text(dir / "grid.yaml", kGrid);
  const std::string experiment = cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci --jobs 2 -o ";

  // Uninterrupted.
  auto whole = run_command(experiment + (dir / "whole").string());
  INFO(whole.output);
  REQUIRE(whole.exit_code == 0);
  CHECK(count(whole.output, "starting ") == 8);
  const std::string summary = read_file(dir / "whole" / "summary.csv");
  for (const std::string env : {"pendulum", "cartpole"})
    for (const std::string arm : {"PPO", "PPO-lr3e-3"}) {
      CAPTURE(env, arm);
      const Recomputed r = recompute(dir / "whole" / "runs" / arm / env, env == "pendulum" ? -1100 : 150);
      CHECK(r.seeds == 2);
      // The row of summary.csv: environment,arm,seeds,reached,median_steps,...,mean_final,...
      const std::regex row(env + "," + arm + ",(\\d+),(\\d+),([^,]*),[^,]*,[^,]*,[^,]*,([^,]*),[^,]*,(\\d+),");
      std::smatch m;
      REQUIRE(std::regex_search(summary, m, row));
      CHECK(std::stoi(m[1]) == r.seeds);
      CHECK(std::stoi(m[2]) == r.reached);
      CHECK(m[3].str() == r.median);
      CHECK(std::stod(m[4]) == Approx(r.mean_final).epsilon(1e-8));
      CHECK(std::stoi(m[5]) == r.held);
    }
  const std::string report = read_file(dir / "whole" / "REPORT.md");
  CHECK_THAT(report, Catch::Matchers::Contains("## pendulum (threshold -1100)"));
  CHECK_THAT(report, Catch::Matchers::Contains("**Verdict: "));
  CHECK(std::filesystem::exists(dir / "whole" / "cartpole.png"));

  // Interrupted once its first run has finished (one run at a time: the second is mid-way).
  const auto part = dir / "part";
  auto interrupted = run_command("sh -c '" + cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci --jobs 1 -o " +
                                 part.string() + " > " + (dir / "part.log").string() + " 2>&1 & pid=$!; " +
                                 "for i in $(seq 1200); do " +  // until a run that has not finished has a checkpoint (at most 60 s)
                                 "found=; for d in " + part.string() + "/runs/*/*/seed-*/; do " +
                                 "[ -f $d/summary.json ] || { ls $d/checkpoints/*.ckpt >/dev/null 2>&1 && found=1; }; done; " +
                                 "[ -n \"$found\" ] && break; sleep 0.05; done; " +
                                 "kill -TERM $pid; wait $pid; echo exit=$?'");
  INFO(read_file(dir / "part.log"));
  CHECK_THAT(interrupted.output, Catch::Matchers::Contains("exit=130"));
  // Running the same command again continues it: finished runs are kept, the interrupted one resumes.
  auto resumed = run_command(experiment + part.string());
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  CHECK(count(resumed.output, "starting ") + count(resumed.output, "resuming ") <= 8);
  CHECK(count(resumed.output, "resuming ") >= 1);
  // Resumed runs continue exactly: the same numbers as the uninterrupted experiment.
  CHECK(comparable_summary(part) == comparable_summary(dir / "whole"));
  CHECK(comparable_report(part) == comparable_report(dir / "whole"));
  // A third time: nothing left to run.
  auto again = run_command(experiment + part.string());
  CHECK(count(again.output, "starting ") + count(again.output, "resuming ") == 0);
}

TEST_CASE("an experiment under MPI runs every run exactly once and reports as the local run", "[experiment][cli][mpi]") {
  const auto dir = scratch_dir("experiment-mpi");
  write_text(dir / "grid.yaml", kGrid);
  // --run-dir, as train takes it (the other cases use -o).
  auto local = run_command(cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci --run-dir " + (dir / "local").string());
  REQUIRE(local.exit_code == 0);
  for (const int ranks : {2, 3}) {
    CAPTURE(ranks);
    const auto out = dir / ("mpi" + std::to_string(ranks));
    auto r = run_command("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_plm_rsh_agent= mpirun --oversubscribe -np " +
                         std::to_string(ranks) + " " + cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci -o " + out.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(count(r.output, "starting ") == 8);  // all eight, once each, across the ranks
    for (int k = 1; k < ranks; ++k) CHECK(count(r.output, "on rank " + std::to_string(k)) >= 1);  // every rank took work
    CHECK(comparable_summary(out) == comparable_summary(dir / "local"));
    CHECK(comparable_report(out) == comparable_report(dir / "local"));
  }
}

TEST_CASE("a selected slice of an experiment runs alone and the full command then runs only the rest", "[experiment][cli]") {
  const auto dir = scratch_dir("experiment-slice");
  write_text(dir / "grid.yaml", kGrid);
  const std::string experiment = cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci -o " + (dir / "out").string();
  auto slice = run_command(experiment + " --arms PPO --environments cartpole --seeds 1");
  INFO(slice.output);
  REQUIRE(slice.exit_code == 0);
  CHECK(count(slice.output, "starting ") == 1);
  CHECK(std::filesystem::exists(dir / "out" / "runs" / "PPO" / "cartpole" / "seed-1" / "summary.json"));
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "runs" / "PPO" / "cartpole" / "seed-0"));
  CHECK(std::filesystem::exists(dir / "out" / "REPORT.md"));  // over what has finished
  // The whole grid afterwards: the finished run is kept, the seven others are listed to run.
  auto listing = run_command(experiment + " --dry-run");
  CHECK(count(listing.output, "finished  ") == 1);
  CHECK(count(listing.output, "to run    ") == 7);
  CHECK(count(listing.output, "finished  ") + count(listing.output, "to run    ") == 8);
  // The claim's rival with two seeds: compared on the one seed both arms have finished.
  auto rival = run_command(experiment + " --arms PPO-lr3e-3 --environments cartpole");
  REQUIRE(rival.exit_code == 0);
  CHECK(count(rival.output, "starting ") == 2);
  const std::string report = read_file(dir / "out" / "REPORT.md");
  CHECK_THAT(report, Catch::Matchers::Contains("cartpole: PPO-lr3e-3 vs PPO: "));
  CHECK_THAT(report, Catch::Matchers::Contains("/1 reached) vs "));
  CHECK_THAT(report, Catch::Matchers::Contains("on the seeds both finished (1)"));
  CHECK_THAT(report, Catch::Matchers::Contains("/1 vs ") && Catch::Matchers::Contains(", last evaluation at the threshold "));
  CHECK_THAT(report, Catch::Matchers::Contains("as few as 1 seed: fewer than 5, not a claim"));
  CHECK_THAT(report, Catch::Matchers::Contains("size=ci --arms PPO-lr3e-3 --environments cartpole`"));  // how it was made
  CHECK_THAT(report, Catch::Matchers::Contains("pendulum: PPO-lr3e-3 vs PPO: not measured yet"));
  // The runs' records alone (config, metrics, summary; no checkpoints), copied elsewhere, give the
  // same report: a folder of them can be kept, re-reported and merged with other slices later.
  const auto records = dir / "records";
  auto copied = run_command("bash " + std::string(ATHLETES_SOURCE_DIR) + "/scripts/experiment_records.sh " + (dir / "out").string() + " " +
                            records.string());
  INFO(copied.output);
  REQUIRE(copied.exit_code == 0);
  CHECK_THAT(copied.output, Catch::Matchers::Contains("copied the records of 3 finished runs"));
  CHECK(std::filesystem::exists(records / "runs" / "PPO" / "cartpole" / "seed-1" / "metrics.csv"));
  CHECK_FALSE(std::filesystem::exists(records / "runs" / "PPO" / "cartpole" / "seed-1" / "checkpoints"));
  std::filesystem::remove(records / "REPORT.md");
  auto rereported = run_command(cli() + " experiment " + (dir / "grid.yaml").string() + " size=ci -o " + records.string() + " --report-only");
  INFO(rereported.output);
  REQUIRE(rereported.exit_code == 0);
  const auto results = [](const std::string& text) { return text.substr(text.find("\n## "), text.find("## Cost") - text.find("\n## ")); };
  CHECK(results(read_file(records / "REPORT.md")) == results(report));
  CHECK(run_command("bash " + std::string(ATHLETES_SOURCE_DIR) + "/scripts/experiment_records.sh " + (dir / "nowhere").string() + " " +
                    records.string())
            .exit_code == 2);
  for (const std::string bad : {" --arms PPX", " --environments hopper", " --seeds 7"}) {
    auto r = run_command(experiment + bad);
    CAPTURE(bad);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Matchers::Contains("the experiment has no"));
  }
}

TEST_CASE("a bad experiment file is refused with file, line and key before anything runs", "[experiment][cli]") {
  const auto dir = scratch_dir("experiment-bad");
  struct Case {
    std::string text, expected;
  };
  const std::string base = std::string(kGrid);
  for (const Case& c : {Case{base + "seeds_typo: [1]\n", "seeds_typo"},
                        Case{std::regex_replace(base, std::regex("against: \\[PPO\\]"), "against: [PPX]"), "no arm named 'PPX'"},
                        Case{std::regex_replace(base, std::regex("agent.lr_actor=3.0e-3"), "agent.lr_actr=3.0e-3"), "lr_actr"},
                        Case{base, "no size named 'huge'"}}) {
    CAPTURE(c.expected);
    write_text(dir / "bad.yaml", c.text);
    const std::string size = c.expected.find("huge") != std::string::npos ? " size=huge" : " size=ci";
    auto r = run_command(cli() + " experiment " + (dir / "bad.yaml").string() + size + " -o " + (dir / "out").string());
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Matchers::Contains(c.expected));
    CHECK_THAT(r.output, Catch::Matchers::Contains("bad.yaml"));
    CHECK_FALSE(std::filesystem::exists(dir / "out" / "runs"));
  }
}

TEST_CASE("every shipped experiment file loads every config at full and CI size, and fig4_1 runs at CI size", "[experiment][cli]") {
  const std::filesystem::path folder = std::filesystem::path(ATHLETES_SOURCE_DIR) / "configs" / "experiments";
  const auto dir = scratch_dir("experiment-files");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(folder)) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    for (const std::string size : {"", " size=ci"}) {
      CAPTURE(e.path().filename().string(), size);
      auto r = run_command(cli() + " experiment " + e.path().string() + size + " --dry-run -o " + (dir / "dry").string());
      INFO(r.output);
      CHECK(r.exit_code == 0);
      CHECK_THAT(r.output, Catch::Matchers::Contains("every config loads"));
    }
  }
  CHECK(files >= 5);
  auto r = run_command(cli() + " experiment " + (folder / "fig4_1.yaml").string() + " size=ci -o " + (dir / "fig4_1").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string report = comparable_report(dir / "fig4_1");
  CHECK_THAT(report, Catch::Matchers::Contains("### 4.1"));
  CHECK(count(report, "| proximal |") == 2);  // a row on each environment
}

TEST_CASE("the report tells a run that stayed solved from one that reached the threshold and fell back", "[experiment][cli][report]") {
  const auto dir = scratch_dir("experiment-held");
  write_text(dir / "grid.yaml", R"(title: Held or lost
environments:
  - {name: cartpole, threshold: 150}
arms:
  - {name: A, recipe: "ppo/{env}"}
  - {name: B, recipe: "ppo/{env}", overrides: [agent.lr_actor=3.0e-3]}
seeds: [0, 1]
claims:
  - {id: "T", statement: "A learns faster", arm: A, against: [B]}
)");
  // Records as a finished run leaves them (the report reads nothing else): A's seed 0 crosses at
  // 2,000 and collapses, seed 1 crosses at 1,000 and holds; B's seed 0 crosses at the end, seed 1 never.
  const auto record = [&](const std::string& arm, int seed, const std::vector<std::pair<int, double>>& evaluations) {
    const auto run = dir / "out" / "runs" / arm / "cartpole" / ("seed-" + std::to_string(seed));
    std::string csv = "env_steps,eval_return_mean\n";
    for (const auto& [steps, value] : evaluations) csv += std::to_string(steps) + "," + std::to_string(value) + "\n";
    write_text(run / "metrics.csv", csv);
    write_text(run / "summary.json", R"({"cpu_seconds": 1.5, "interrupted": 0, "wall_seconds": 2.5})");
  };
  record("A", 0, {{1000, 100}, {2000, 200}, {3000, 90}});
  record("A", 1, {{1000, 160}, {2000, 170}, {3000, 180}});
  record("B", 0, {{1000, 50}, {2000, 120}, {3000, 155}});
  record("B", 1, {{1000, 20}, {2000, 30}, {3000, 40}});
  auto r = run_command(cli() + " experiment " + (dir / "grid.yaml").string() + " -o " + (dir / "out").string() + " --report-only");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string summary = read_file(dir / "out" / "summary.csv");
  CHECK_THAT(summary, Catch::Matchers::Contains("final_at_threshold"));
  CHECK_THAT(summary, Catch::Matchers::Contains("cartpole,A,2,2,1500,1000,2000,135,135,45,1,"));
  CHECK_THAT(summary, Catch::Matchers::Contains("cartpole,B,2,1,never,3000,3000,97.5,97.5,57.5,1,"));
  const std::string report = read_file(dir / "out" / "REPORT.md");
  CHECK_THAT(report, Catch::Matchers::Contains("| A | 2 | 2/2 | 2000, 1000 | 1500 | 1000–2000 | 90.0, 180.0 | 1/2 |"));
  CHECK_THAT(report, Catch::Matchers::Contains("median steps to threshold 1500 (2/2 reached) vs never (1/2), last evaluation at the threshold 1/2 vs 1/2: better"));
}
