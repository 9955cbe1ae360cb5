// athletes experiment FILE.yaml [size=NAME] [-o DIR] [--jobs N] [--arms A,B] [--environments E]
// [--seeds 0,1] [--report-only]: every run of an experiment's grid (or the selected slice of it),
// then its REPORT.md over all runs that have finished. Every distinct config is loaded (and so checked) before
// anything runs; finished runs are skipped and interrupted ones resume from their checkpoints,
// so the same command continues an experiment. Under `mpirun -np N` the ranks share the runs.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <set>
#include <sstream>

#include "athletes/config/error.hpp"
#include "athletes/tools/experiment.hpp"
#include "athletes/registry.hpp"
#include "athletes/run_config.hpp"
#include "commands.hpp"
#include "experiment_scheduler.hpp"

namespace athletes::cli {
namespace {

std::atomic<bool> g_experiment_stop{false};
extern "C" void on_experiment_signal(int) { g_experiment_stop.store(true); }

}  // namespace

Command add_experiment(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("experiment", "Run a grid of runs (arms × environments × seeds) and write its REPORT.md");
  struct Options {
    std::string file, size, output;
    int jobs = 0;
    bool report_only = false, dry_run = false;
    RunSelection selection;
  };
  auto o = std::make_shared<Options>();
  sub->add_option("file", o->file, "The experiment (configs/experiments/*.yaml)")->required()->check(CLI::ExistingFile);
  sub->add_option("size", o->size, "size=NAME: a smaller variant the file defines (e.g. size=ci)");
  sub->add_option("-o,--output,--run-dir", o->output, "The experiment's folder (default: runs/experiments/NAME[-SIZE]); --run-dir as for train");
  sub->add_option("--jobs", o->jobs, "Runs at a time on this machine (default: one per core)")->check(CLI::PositiveNumber);
  sub->add_option("--arms", o->selection.arms, "Run only these arms (comma-separated names)")->delimiter(',');
  sub->add_option("--environments", o->selection.environments, "Run only on these environments")->delimiter(',');
  sub->add_option("--seeds", o->selection.seeds, "Run only these seeds")->delimiter(',');
  sub->add_flag("--report-only", o->report_only, "Write REPORT.md from the runs already finished; run nothing");
  sub->add_flag("--dry-run", o->dry_run, "Check every config and list the runs; run nothing");
  auto* g = &global;
  return {sub, [o, g] {
            std::string size = o->size;
            if (!size.empty()) {
              if (size.rfind("size=", 0) != 0) throw CLI::ValidationError("size", "expected size=NAME, not '" + size + "'");
              size = size.substr(5);
            }
            const std::filesystem::path file = o->file;
            std::filesystem::path output = o->output;
            if (output.empty())
              output = std::filesystem::path("runs") / "experiments" / (file.stem().string() + (size.empty() || size == "full" ? "" : "-" + size));
            const ExperimentPlan plan = plan_experiment(file, size, output);
            ExperimentPlan slice;
            try {
              slice = select_runs(plan, o->selection);
            } catch (const std::invalid_argument& e) {
              throw CLI::ValidationError("selection", e.what());
            }
            std::string command = "athletes experiment " + file.string() + (o->size.empty() ? "" : " " + o->size);
            auto add_selection = [&command](const char* flag, const auto& values) {
              if (values.empty()) return;
              command += std::string(" ") + flag + " ";
              for (std::size_t k = 0; k < values.size(); ++k) {
                std::ostringstream v;
                v << values[k];
                command += (k ? "," : "") + v.str();
              }
            };
            add_selection("--arms", o->selection.arms);
            add_selection("--environments", o->selection.environments);
            add_selection("--seeds", o->selection.seeds);
            if (!o->report_only) {
              // Every distinct config loaded before any run starts: a bad one stops everything here.
              std::set<std::pair<std::string, std::vector<std::string>>> checked;
              for (const auto& run : slice.runs) {
                if (!run.program.empty()) {
                  RunLauncher::program_path(run.program);  // there, or an error before anything runs
                  continue;
                }
                std::vector<std::string> overrides(run.overrides.begin(), run.overrides.end() - 1);  // the seed aside
                if (checked.insert({run.recipe, overrides}).second) {
                  try {
                    load_run(run.recipe, run.overrides, g->plugins);
                  } catch (const config::ConfigErrors& all) {
                    std::string problems;
                    for (const auto& e : all.errors()) problems += std::string(problems.empty() ? "" : "; ") + e.what();
                    throw config::ConfigError(run.origin, run.origin_path, "arm " + run.arm + " on " + run.environment + ": " + problems);
                  } catch (const config::ConfigError& e) {
                    throw config::ConfigError(run.origin, run.origin_path, "arm " + run.arm + " on " + run.environment + ": " + e.what());
                  } catch (const UnknownComponent& e) {
                    throw config::ConfigError(run.origin, run.origin_path, "arm " + run.arm + " on " + run.environment + ": " + e.what());
                  }
                }
              }
            }
            auto finish = [&](int failures) {
              write_experiment_report(plan, command);
              std::cout << "wrote " << (plan.output / "REPORT.md").string() << (failures ? " (" + std::to_string(failures) + " runs failed)" : "")
                        << "\n";
              if (g_experiment_stop.load()) return int(kInterrupted);
              return failures ? int(kFailure) : int(kOk);
            };
            if (o->dry_run) {
              for (const auto& run : slice.runs)
                std::cout << (run_state(run.dir) == RunState::finished ? "finished  " : "to run    ") << run.arm << " " << run.environment
                          << " seed " << run.seed << ": athletes train " << run.recipe << " ... (" << run.overrides.size() << " overrides)\n";
              std::cout << slice.runs.size() << " runs; every config loads\n";
              return int(kOk);
            }
            if (o->report_only) return finish(0);
            std::filesystem::create_directories(plan.output);
            g_experiment_stop.store(false);
            std::signal(SIGINT, on_experiment_signal);
            std::signal(SIGTERM, on_experiment_signal);
            RunLauncher launcher{g->plugins, &g_experiment_stop};
            if (under_mpi()) return run_with_mpi(slice, launcher, finish);
            const int jobs = o->jobs > 0 ? o->jobs : static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
            const int failures = run_locally(slice, launcher, jobs);
            return finish(failures);
          }};
}

}  // namespace athletes::cli
