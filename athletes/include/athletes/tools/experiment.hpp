#pragma once
// An experiment: a grid of training runs -- named arms (a recipe and its overrides) × environments
// × seeds -- described in one YAML file (configs/experiments/), run by `athletes experiment`
// locally or on an MPI cluster, and aggregated into REPORT.md: steps-to-threshold tables, mean ±
// std curves and a verdict on each claim the file states.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "athletes/config/node.hpp"
#include "athletes/config/types.hpp"

namespace athletes {

ATHLETES_ENUM(ClaimMetric, steps_to_threshold, final_return)

/// One algorithm of the comparison: a recipe ("{env}" stands for the environment's name), or a
/// measuring program built beside `athletes` (bench/: world_accuracy, derivatives), run once per
/// environment with `args` ("{env}", "{seeds}" -- the seeds comma-separated -- and "{dir}", its
/// output folder, substituted); its printout and pictures go into the report.
struct ExperimentArm {
  std::string name;    // the label in tables and plots, and the run folder's name
  std::string recipe;  // a config file or name, e.g. "lbpo/{env}" (configs/lbpo/pendulum.yaml)
  std::vector<std::string> overrides;
  std::string program;  // instead of a recipe
  std::vector<std::string> args;
};

struct ExperimentEnvironment {
  std::string name;                  // substituted for {env}
  std::optional<double> threshold;   // the return that counts as solved (steps to threshold)
  std::vector<std::string> overrides;  // for every arm on this environment
};

/// A statement of the thesis checked against the measurements: `arm` against each rival on each
/// environment (fewer median steps to threshold, or a higher median final return).
struct ExperimentClaim {
  std::string id;         // "4.7"
  std::string statement;  // the thesis's words
  std::string arm;
  std::vector<std::string> against;
  std::vector<std::string> environments;  // empty: all of the experiment's
  ClaimMetric metric = ClaimMetric::steps_to_threshold;
};

/// Overrides a size adds to one arm only (keys only that arm's config has).
struct ExperimentArmOverrides {
  std::string name;
  std::vector<std::string> overrides;
};

/// A named variant of the grid (`size=ci`): fewer seeds or environments, shorter runs.
struct ExperimentSize {
  std::string name;
  std::optional<std::vector<std::int64_t>> seeds;
  std::optional<std::vector<std::string>> environments;
  std::vector<std::string> overrides;  // after every other override
  std::vector<ExperimentArmOverrides> arms;  // then these, for the named arms
};

struct ExperimentConfig {
  std::string title;
  std::string description;
  std::vector<ExperimentEnvironment> environments;
  std::vector<ExperimentArm> arms;
  std::vector<std::int64_t> seeds{0, 1, 2, 3, 4};
  std::vector<std::string> overrides;  // for every run
  std::vector<ExperimentSize> sizes;
  std::vector<ExperimentClaim> claims;
};

struct PlannedRun {
  std::string arm, environment;
  std::int64_t seed = 0;
  std::string recipe;                  // resolved: a file path where one was found
  std::vector<std::string> overrides;  // all of them, in order, the seed last
  std::filesystem::path dir;           // output/runs/ARM/ENV/seed-S
  std::string program;                 // a program arm's (then `overrides` are its arguments)
  config::Mark origin;                 // where the file defines the arm (for errors in its config)
  std::string origin_path;             // "arms.1"
};

struct ExperimentPlan {
  ExperimentConfig config;
  std::filesystem::path file, output;
  std::string size;  // empty: full size
  std::vector<PlannedRun> runs;  // seed-major: stopped early, every arm has the same seeds done
};

/// Reads and checks an experiment file (unknown keys, duplicate names, unknown arms in claims
/// and an unknown size are errors naming file, line and key) and lays out its runs under `output`.
ExperimentPlan plan_experiment(const std::filesystem::path& file, const std::string& size, const std::filesystem::path& output);

/// A slice of the grid to run now (`--arms`, `--environments`, `--seeds`): empty lists select
/// all. The report is still written over the whole plan, with what has finished.
struct RunSelection {
  std::vector<std::string> arms, environments;
  std::vector<std::int64_t> seeds;
};
/// The plan's runs in the selection, in the plan's order; a name or seed the plan does not have
/// is an error (std::invalid_argument) naming what it has.
ExperimentPlan select_runs(const ExperimentPlan& plan, const RunSelection& selection);

enum class RunState { fresh, resumable, finished };
/// finished: summary.json says it ran to its end (a program's run: its `finished` marker);
/// resumable: it has a checkpoint; else fresh.
RunState run_state(const std::filesystem::path& dir);
/// Marks a program's run as done (it exited 0).
void mark_program_finished(const std::filesystem::path& dir);

/// What a finished run measured.
struct RunResult {
  bool finished = false;
  std::optional<std::int64_t> steps_to_threshold;  // the first evaluation at or above the threshold
  std::optional<double> final_return;              // the last evaluation's mean return
  double wall_seconds = 0, cpu_seconds = 0;
};
RunResult read_run_result(const std::filesystem::path& dir, std::optional<double> threshold);

/// One arm on one environment, over its finished seeds.
struct ArmSummary {
  std::string arm, environment;
  std::vector<std::int64_t> seeds;
  std::vector<RunResult> runs;
  int reached = 0;
  int held = 0;  // seeds whose last evaluation is at the threshold or above: solved at the end, not only once
  std::optional<double> median_steps;  // a seed that never reached counts as +inf; nullopt: the median is "never"
  std::optional<std::int64_t> min_steps, max_steps;
  std::optional<double> median_final, mean_final, std_final;
  double median_cpu_seconds = 0, median_wall_seconds = 0;
};
std::vector<ArmSummary> summarize_experiment(const ExperimentPlan& plan);

/// Writes REPORT.md, summary.csv (one row per arm and environment) and a curve plot per
/// environment into the plan's output folder; `command` is how the experiment was run.
void write_experiment_report(const ExperimentPlan& plan, const std::string& command);

}  // namespace athletes
