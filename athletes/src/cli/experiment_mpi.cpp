// An experiment across MPI ranks: rank 0 holds the queue of unfinished runs and hands out one run
// at a time to whichever rank asks (itself included, between polls), so ranks on machines of
// any speed stay busy and every run is done exactly once. Each rank runs its run as a child
// process; the run directories are on a shared file system, as on any cluster.
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "experiment_scheduler.hpp"

#ifdef ATHLETES_HAVE_MPI
#include <mpi.h>
#endif

namespace athletes::cli {

#ifndef ATHLETES_HAVE_MPI

bool under_mpi() { return false; }
int run_with_mpi(const ExperimentPlan&, const RunLauncher&, const std::function<int(int)>&) {
  throw std::runtime_error("this build of athletes has no MPI (install libopenmpi-dev and rebuild)");
}

#else

namespace {
constexpr int kRequest = 1, kAssign = 2;
constexpr int kNoMoreWork = -1;
}  // namespace

bool under_mpi() {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS"})
    if (const char* v = std::getenv(variable); v && *v) return true;
  return false;
}

int run_with_mpi(const ExperimentPlan& plan, const RunLauncher& launcher, const std::function<int(int)>& finish) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SINGLE, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int failures = 0;
  if (rank == 0) {
    const auto pending = unfinished_runs(plan);
    std::cout << plan.runs.size() - pending.size() << " of " << plan.runs.size() << " runs already finished; " << pending.size()
              << " to run on " << size << " MPI ranks\n" << std::flush;
    std::size_t next = 0;
    int workers = size - 1, own = -1;  // own: the pid of rank 0's run
    std::size_t own_run = 0;
    while (workers > 0 || own >= 0 || (next < pending.size() && !launcher.stop->load())) {
      bool busy = false;
      if (own < 0 && next < pending.size() && !launcher.stop->load()) {
        own_run = pending[next++];
        own = launcher.start(plan.runs[own_run]);
        busy = true;
      }
      int flag = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, kRequest, MPI_COMM_WORLD, &flag, &status);
      if (flag) {
        int result = 0;
        MPI_Recv(&result, 1, MPI_INT, status.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (result > 0 && result != 130) ++failures;
        int assignment = kNoMoreWork;
        if (next < pending.size() && !launcher.stop->load()) assignment = static_cast<int>(pending[next++]);
        else --workers;
        MPI_Send(&assignment, 1, MPI_INT, status.MPI_SOURCE, kAssign, MPI_COMM_WORLD);
        busy = true;
      }
      if (own >= 0) {
        if (launcher.stop->load()) kill(own, SIGINT);
        const int code = launcher.poll(own);
        if (code >= 0) {
          launcher.record(plan.runs[own_run], code);
          std::cout << (code == 0 ? "finished " : "stopped ") << plan.runs[own_run].dir.string() << " on rank 0\n" << std::flush;
          if (code != 0 && code != 130) ++failures;
          own = -1;
          busy = true;
        }
      }
      if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  } else {
    int result = 0;  // 0 before the first run
    for (;;) {
      MPI_Send(&result, 1, MPI_INT, 0, kRequest, MPI_COMM_WORLD);
      int assignment = kNoMoreWork;
      MPI_Recv(&assignment, 1, MPI_INT, 0, kAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (assignment == kNoMoreWork) break;
      const PlannedRun& run = plan.runs[static_cast<std::size_t>(assignment)];
      result = launcher.wait(launcher.start(run));
      launcher.record(run, result);
      std::cout << (result == 0 ? "finished " : "stopped ") << run.dir.string() << " on rank " << rank << "\n" << std::flush;
    }
  }
  // Every rank's runs are finished before rank 0 reads them back.
  MPI_Barrier(MPI_COMM_WORLD);
  int total = 0;
  MPI_Reduce(&failures, &total, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
  int code = 0;
  if (rank == 0) code = finish(total);
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return code;
}

#endif

}  // namespace athletes::cli
