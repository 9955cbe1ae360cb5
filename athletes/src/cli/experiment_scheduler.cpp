#include "experiment_scheduler.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <stdexcept>
#include <system_error>
#include <thread>

extern char** environ;

namespace athletes::cli {

namespace {

std::string self_executable() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program's path to start runs: " + ec.message());
  return p.string();
}

std::string describe(const PlannedRun& r) {
  return r.arm + " on " + r.environment + (r.program.empty() ? ", seed " + std::to_string(r.seed) : "");
}

}  // namespace

std::string RunLauncher::program_path(const std::string& program) {
  const auto path = std::filesystem::path(self_executable()).parent_path() / program;
  if (!std::filesystem::is_regular_file(path))
    throw std::invalid_argument("no program " + program + " beside " + self_executable() +
                                " (the measuring programs are built into build/bin with ATHLETES_BUILD_BENCH)");
  return path.string();
}

void RunLauncher::record(const PlannedRun& run, int code) const {
  if (!run.program.empty() && code == 0) mark_program_finished(run.dir);
}

int RunLauncher::start(const PlannedRun& run) const {
  if (!run.program.empty()) return start_program(run);
  std::vector<std::string> args{self_executable()};
  for (const auto& p : plugins) {
    args.push_back("--plugin");
    args.push_back(p);
  }
  args.push_back("train");
  const RunState state = run_state(run.dir);
  if (state == RunState::resumable) {
    args.push_back("--resume");
    args.push_back(run.dir.string());
  } else {
    std::filesystem::remove_all(run.dir);  // a run that died before its first checkpoint starts over
    std::filesystem::create_directories(run.dir.parent_path());
    args.push_back(run.recipe);
    args.insert(args.end(), run.overrides.begin(), run.overrides.end());
    args.push_back("--run-dir");
    args.push_back(run.dir.string());
  }
  const int pid = spawn(args, run.dir.string() + ".out", run);
  std::cout << (state == RunState::resumable ? "resuming " : "starting ") << describe(run) << " (" << run.dir.string() << ")\n"
            << std::flush;
  return pid;
}

int RunLauncher::start_program(const PlannedRun& run) const {
  std::vector<std::string> args{program_path(run.program)};
  args.insert(args.end(), run.overrides.begin(), run.overrides.end());
  std::filesystem::remove_all(run.dir);
  std::filesystem::create_directories(run.dir);
  const int pid = spawn(args, run.dir.string() + ".out", run);
  std::cout << "starting " << describe(run) << " (" << run.program << ", " << run.dir.string() << ")\n" << std::flush;
  return pid;
}

int RunLauncher::spawn(std::vector<std::string> args, const std::string& log, const PlannedRun& run) {
  // The run's console output beside its directory (the directory itself is the run's).
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (error != 0) throw std::system_error(error, std::generic_category(), "cannot start " + describe(run));
  return pid;
}

int RunLauncher::poll(int pid) const {
  int status = 0;
  pid_t done;
  do done = waitpid(pid, &status, WNOHANG);
  while (done < 0 && errno == EINTR);
  if (done == 0) return -1;
  if (done < 0) return 1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int RunLauncher::wait(int pid) const {
  bool forwarded = false;
  for (;;) {
    if (stop->load() && !forwarded) {
      kill(pid, SIGINT);  // the run writes a checkpoint and stops; the next invocation resumes it
      forwarded = true;
    }
    const int code = poll(pid);
    if (code >= 0) return code;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::vector<std::size_t> unfinished_runs(const ExperimentPlan& plan) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (run_state(plan.runs[i].dir) != RunState::finished) out.push_back(i);
  return out;
}

int run_locally(const ExperimentPlan& plan, const RunLauncher& launcher, int jobs) {
  const auto pending = unfinished_runs(plan);
  std::cout << plan.runs.size() - pending.size() << " of " << plan.runs.size() << " runs already finished; " << pending.size()
            << " to run, " << jobs << " at a time\n";
  std::map<int, std::size_t> running;  // pid -> run
  std::size_t next = 0;
  int failures = 0;
  bool stopping = false;
  while (next < pending.size() || !running.empty()) {
    while (running.size() < static_cast<std::size_t>(jobs) && next < pending.size() && !launcher.stop->load()) {
      const std::size_t i = pending[next++];
      running[launcher.start(plan.runs[i])] = i;
    }
    if (launcher.stop->load() && !stopping) {
      stopping = true;
      next = pending.size();
      for (const auto& [pid, i] : running) kill(pid, SIGINT);  // each writes a checkpoint and stops
    }
    bool any = false;
    for (auto it = running.begin(); it != running.end();) {
      const int code = launcher.poll(it->first);
      if (code < 0) {
        ++it;
        continue;
      }
      any = true;
      const PlannedRun& r = plan.runs[it->second];
      launcher.record(r, code);
      std::cout << (code == 0 ? "finished " : "stopped ") << describe(r) << (code == 0 ? "" : " (exit code " + std::to_string(code) + ", see " + r.dir.string() + ".out)")
                << "\n" << std::flush;
      if (code != 0 && code != 130) ++failures;
      it = running.erase(it);
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return failures;
}

}  // namespace athletes::cli
