#pragma once
// The subcommands of `athletes`. Each adds itself to the app and runs when selected.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace athletes {
struct LoadedRun;
class Session;
}  // namespace athletes

namespace athletes::cli {

/// Exit codes of the command (also in the README).
enum Exit : int {
  kOk = 0,
  kFailure = 1,      // a runtime error while running
  kBadInput = 2,     // bad config, override, plugin or command line: nothing ran
  kCheckFailed = 3,  // check-env found values beyond tolerance
  kNonFinite = 4,    // training stopped on non-finite numbers
  kInterrupted = 130,
};

struct GlobalOptions {
  std::string log_level = "info";
  std::vector<std::string> plugins;
};

struct Command {
  CLI::App* app;             // the subcommand
  std::function<int()> run;  // runs it once parsed; returns the exit code
};

Command add_train(CLI::App& app, GlobalOptions& global);
Command add_config(CLI::App& app, GlobalOptions& global);
Command add_list(CLI::App& app, GlobalOptions& global);
Command add_check_env(CLI::App& app, GlobalOptions& global);
Command add_eval(CLI::App& app, GlobalOptions& global);
Command add_plot(CLI::App& app, GlobalOptions& global);
Command add_export(CLI::App& app, GlobalOptions& global);

/// A finished run's agent, rebuilt from its config.yaml and loaded from its latest checkpoint
/// (eval, export). The session refers to the loaded config, so both live here.
struct TrainedRun {
  std::unique_ptr<LoadedRun> run;
  std::unique_ptr<Session> session;
  std::filesystem::path checkpoint;
  TrainedRun();
  TrainedRun(TrainedRun&&) noexcept;
  ~TrainedRun();
};
TrainedRun load_trained_run(const std::filesystem::path& dir, const std::vector<std::string>& plugins);

/// Loads the --plugin libraries given before the subcommand.
void load_global_plugins(const GlobalOptions& global);

/// Splits `[CONFIG] [overrides...]`: the first argument that is not an override is the config.
void split_config_and_overrides(const std::vector<std::string>& args, std::string& config,
                                std::vector<std::string>& overrides);

}  // namespace athletes::cli
