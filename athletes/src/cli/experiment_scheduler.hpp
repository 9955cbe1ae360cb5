#pragma once
// Running an experiment's runs as child processes of this program (`athletes train`): locally at
// most `jobs` at a time, or, under mpirun, one per MPI rank from a queue rank 0 hands out.
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "athletes/tools/experiment.hpp"

namespace athletes::cli {

struct RunLauncher {
  std::vector<std::string> plugins;
  std::atomic<bool>* stop = nullptr;  // set by SIGINT/SIGTERM: no new runs, running ones are interrupted
  /// Starts run i (fresh, or resumed from its checkpoint) and returns the child's pid.
  int start(const PlannedRun& run) const;
  /// Called once a run's child has ended with `code`: a program's run that succeeded is marked finished.
  void record(const PlannedRun& run, int code) const;
  /// The executable of a program arm (beside this program); throws if it is not there.
  static std::string program_path(const std::string& program);
  /// The exit code of a finished child (128 + signal if killed), or -1 while it runs.
  int poll(int pid) const;
  /// Waits for `pid`, forwarding a stop to it. Returns its exit code.
  int wait(int pid) const;

 private:
  int start_program(const PlannedRun& run) const;
  static int spawn(std::vector<std::string> args, const std::string& log, const PlannedRun& run);
};

/// The runs of `plan` not yet finished, in plan order.
std::vector<std::size_t> unfinished_runs(const ExperimentPlan& plan);

/// Runs the unfinished runs, at most `jobs` at a time. Returns how many failed.
int run_locally(const ExperimentPlan& plan, const RunLauncher& launcher, int jobs);

/// True when this process was started by mpirun with more than one rank (and MPI is built in).
bool under_mpi();
/// Runs the plan across the MPI ranks (rank 0 also writes the report through `finish`).
/// Returns this rank's exit code.
int run_with_mpi(const ExperimentPlan& plan, const RunLauncher& launcher, const std::function<int(int failures)>& finish);

}  // namespace athletes::cli
