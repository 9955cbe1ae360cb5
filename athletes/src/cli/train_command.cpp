// athletes train [CONFIG] [overrides...]: validate everything, then build, then create the run
// directory and run. A bad config fails before any file is written.
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/compose.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/tools/plot.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/runner.hpp"
#include "athletes/training.hpp"
#include "commands.hpp"

namespace athletes::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

struct TrainOptions {
  std::vector<std::string> args;
  std::string run_dir;
  std::string resume;
  std::optional<std::uint64_t> seed;
  std::string seeds;
};

std::vector<std::uint64_t> parse_seed_list(const std::string& s) {
  std::vector<std::uint64_t> out;
  std::size_t pos = 0;
  while (pos < s.size()) {
    auto comma = s.find(',', pos);
    auto word = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      v = std::stoull(word, &used);
    } catch (...) {
      used = 0;
    }
    if (word.empty() || used != word.size()) throw CLI::ValidationError("--seeds", "expected a comma-separated list of seeds, got '" + s + "'");
    out.push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

// What a resumed run may change: how long it runs and how it reports, evaluates and checkpoints,
// not what it learns (SB3's learn(..., reset_num_timesteps=False) continues a run for longer).
const std::vector<std::string> kResumableKeys = {"runner.total_steps",     "runner.report_every",  "runner.eval_every",
                                                 "runner.eval_episodes",   "runner.checkpoint_every", "runner.keep_checkpoints",
                                                 "runner.keep_best",       "runner.stop_at_eval_return", "runner.progress_bar",
                                                 "runner.progress_interval"};

void check_resumable(const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const std::string key = o.substr(0, eq);
    if (eq != std::string::npos && std::find(kResumableKeys.begin(), kResumableKeys.end(), key) != kResumableKeys.end()) continue;
    std::string allowed;
    for (const auto& k : kResumableKeys) allowed += (allowed.empty() ? "" : ", ") + k;
    throw CLI::ValidationError("--resume", "'" + o + "': a resumed run keeps what it learns with; it may change only " + allowed);
  }
}

// The run's config before a resume changed it, kept as config_history/N.yaml (oldest first).
void keep_config_history(const RunDirectory& dir, const std::vector<std::string>& overrides) {
  const auto history = dir.file("config_history");
  std::filesystem::create_directories(history);
  std::size_t n = 1;
  while (std::filesystem::exists(history / (std::to_string(n) + ".yaml"))) ++n;
  std::filesystem::copy_file(dir.file("config.yaml"), history / (std::to_string(n) + ".yaml"));
}

int train_one(const TrainOptions& o, const GlobalOptions& g) {
  std::string config;
  std::vector<std::string> overrides;
  split_config_and_overrides(o.args, config, overrides);
  const bool resume = !o.resume.empty();
  std::filesystem::path dir_path;
  if (resume) {
    // split_config_and_overrides takes a first argument without '=' for the config.
    if (!config.empty()) throw CLI::ValidationError("--resume", "a resumed run uses its saved config; give no CONFIG");
    if (o.seed) throw CLI::ValidationError("--resume", "a resumed run keeps its seed");
    check_resumable(overrides);
    dir_path = o.resume;
    config = (dir_path / "config.yaml").string();
  } else if (config.empty()) {
    config = default_config_name();
  }
  if (o.seed) overrides.push_back("seed=" + std::to_string(*o.seed));

  LoadedRun run = load_run(config, overrides, g.plugins);
  if (!resume) dir_path = o.run_dir.empty() ? RunDirectory::default_path(run.primary) : std::filesystem::path(o.run_dir);

  // Built before the run directory exists: a component that rejects its config writes nothing.
  Session session(run);

  RunDirectory dir(dir_path, resume);
  add_log_file(dir.file("train.log"));
  if (!resume) dir.write_config(config::emit_yaml(run.resolved));
  if (resume && !overrides.empty()) {
    keep_config_history(dir, overrides);
    dir.write_config(config::emit_yaml(run.resolved));
    std::string changed;
    for (const auto& ov : overrides) changed += (changed.empty() ? "" : " ") + ov;
    dir.event("config_changed", {}, changed);
    logger()->info("resumed with {} (the config before: config_history/)", changed);
  }
  logger()->info("run directory {}", dir.path().string());

  g_stop.store(false);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  RunOutcome outcome = session.run(&dir, &g_stop, resume);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  try {
    // Named after the run, not the file: what learned where, with which seed.
    const std::string label = run.config.agent.type() + " on " + session.env().spec().id + ", seed " + std::to_string(run.config.seed);
    plot_learning_curves({CurveGroup{label, {dir.path()}}}, dir.file("learning_curve.png"));
  } catch (const std::exception& e) {
    logger()->warn("no learning curve drawn: {}", e.what());
  }
  if (outcome.non_finite) return kNonFinite;
  if (outcome.interrupted) return kInterrupted;
  return kOk;
}

// --seeds: one process per seed, at most one per core, then the curves are aggregated.
int train_seeds(const TrainOptions& o, const GlobalOptions& g, const std::vector<std::uint64_t>& seeds) {
  std::string config;
  std::vector<std::string> overrides;
  split_config_and_overrides(o.args, config, overrides);
  if (config.empty()) config = default_config_name();
  LoadedRun probe = load_run(config, overrides, g.plugins);  // validate once before forking
  std::filesystem::path base = o.run_dir.empty() ? RunDirectory::default_path(probe.primary) : std::filesystem::path(o.run_dir);
  std::filesystem::create_directories(base);
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  std::vector<std::filesystem::path> dirs;
  int failures = 0, running = 0;
  auto wait_one = [&] {
    int status = 0;
    if (wait(&status) > 0) {
      --running;
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failures;
    }
  };
  for (auto seed : seeds) {
    if (running >= cores) wait_one();
    TrainOptions one = o;
    one.seed = seed;
    one.seeds.clear();
    one.run_dir = (base / ("seed-" + std::to_string(seed))).string();
    dirs.push_back(one.run_dir);
    pid_t pid = fork();
    if (pid == 0) {
      int code = kFailure;
      try {
        code = train_one(one, g);
      } catch (const std::exception& e) {
        std::cerr << "athletes (seed " << seed << "): " << e.what() << "\n";
      }
      std::cout.flush();
      _exit(code);
    }
    ++running;
  }
  while (running > 0) wait_one();
  write_seed_aggregate(base, dirs);
  try {
    plot_learning_curves(dirs, base / "learning_curve.png");
  } catch (const std::exception& e) {
    logger()->warn("no learning curve drawn: {}", e.what());
  }
  logger()->info("{} seeds finished in {} ({} failed)", seeds.size(), base.string(), failures);
  return failures ? kFailure : kOk;
}

}  // namespace

Command add_train(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("train", "Train an agent (default config: " + default_config_name() + ")");
  auto o = std::make_shared<TrainOptions>();
  sub->add_option("args", o->args, "[CONFIG] [key=value | +key=value | ~key | group=option ...]");
  sub->add_option("--run-dir", o->run_dir, "Run directory (default: runs/<config>-<time>)");
  sub->add_option("--resume", o->resume, "Continue the run in this directory from its last checkpoint");
  sub->add_option("--seed", o->seed, "Override the config's seed");
  sub->add_option("--seeds", o->seeds, "Comma-separated seeds, run in parallel processes and aggregated");
  auto* g = &global;
  return {sub, [o, g] {
            if (!o->seeds.empty()) return train_seeds(*o, *g, parse_seed_list(o->seeds));
            return train_one(*o, *g);
          }};
}

}  // namespace athletes::cli
