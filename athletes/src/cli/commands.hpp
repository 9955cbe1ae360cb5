#pragma once
// The subcommands of `athletes`. Each adds itself to the app and runs when selected.
#include <CLI/CLI.hpp>

#include "athletes/render.hpp"

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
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
Command add_render(CLI::App& app, GlobalOptions& global);
Command add_world(CLI::App& app, GlobalOptions& global);
Command add_experiment(CLI::App& app, GlobalOptions& global);

/// A finished run's agent, rebuilt from its config.yaml and loaded from one of its checkpoints
/// (eval, render, export): `last` (the newest), `best` (the best evaluation's) or a file. The
/// session refers to the loaded config, so both live here.
struct TrainedRun {
  std::unique_ptr<LoadedRun> run;
  std::unique_ptr<Session> session;
  std::filesystem::path checkpoint;
  TrainedRun();
  TrainedRun(TrainedRun&&) noexcept;
  ~TrainedRun();
};
TrainedRun load_trained_run(const std::filesystem::path& dir, const std::vector<std::string>& plugins,
                            const std::string& checkpoint = "last");
/// `--checkpoint best|last|FILE` on a command that loads a trained run.
void add_checkpoint_option(CLI::App& command, std::string& which);

/// What `athletes render` (and `eval --render`) draws.
struct RenderRequest {
  std::filesystem::path output;  // the GIF
  std::int64_t episodes = 1;
  std::uint64_t seed = 12345;      // episode i starts from seed + i, as eval's sub-environment i
  std::optional<std::int64_t> every;  // a frame every K steps (default: at most 50 a second)
  RenderSize size;                  // 0 × 0: the environment's
};
struct RenderSummary {
  struct Episode {
    double episode_return;
    std::int64_t length;
    int frames;
  };
  std::vector<Episode> episodes;
  int frames = 0;
  std::int64_t every = 1;
  RenderSize size;
};
RenderSummary render_episodes(const TrainedRun& trained, const std::filesystem::path& run_dir, const RenderRequest& request,
                              const std::vector<std::string>& plugins);
void print_render_summary(const RenderSummary& summary, const std::filesystem::path& output);
/// "600x400" -> {600, 400}; empty -> 0 × 0.
RenderSize parse_render_size(const std::string& text);

/// Loads the --plugin libraries given before the subcommand.
void load_global_plugins(const GlobalOptions& global);

/// Splits `[CONFIG] [overrides...]`: the first argument that is not an override is the config.
void split_config_and_overrides(const std::vector<std::string>& args, std::string& config,
                                std::vector<std::string>& overrides);

}  // namespace athletes::cli
