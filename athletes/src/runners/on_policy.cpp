// The OnPolicy and OffPolicy runners: collect a rollout, update, evaluate, report and checkpoint
// until `total_steps`. The rollout is the runner's (its collector steps the environment); the
// loop's other steps are small objects that keep their own schedules (loop_steps.hpp). The two
// differ in what they ask of the agent: OnPolicy hands it rollouts of `rollout_steps` to learn
// from and forget (PPO); OffPolicy hands it every `train_freq` steps to add to the replay data
// the agent keeps (SAC: its `buffer_size`, `learning_starts` and `gradient_steps`, as in SB3).
#include <ATen/ATen.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "athletes/agent.hpp"
#include "athletes/numerics/allocator.hpp"
#include "athletes/build_context.hpp"
#include "athletes/collector.hpp"
#include "athletes/environment.hpp"
#include "athletes/interrupt.hpp"
#include "athletes/progress.hpp"
#include "athletes/registry.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/runner.hpp"
#include "loop_steps.hpp"

namespace athletes {
namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

bool all_finite(const Metrics& m, std::string& bad) {
  for (const auto& [k, v] : m)
    if (!std::isfinite(v)) {
      bad = k;
      return false;
    }
  return true;
}

// An update longer than this is run interruptibly: its starting state is kept, so that SIGINT
// inside it stops the run at once and the checkpoint holds that state (the update is redone on
// resume). Shorter updates just finish: keeping their state would cost more than they do.
constexpr double kInterruptibleUpdateSeconds = 0.25;

}  // namespace

// The schedules both runners share.
#define ATHLETES_RUNNER_SCHEDULES                                                                          \
  config::Bounded<std::int64_t, 1, 1000000000000> report_every = 1600;                                    \
  std::optional<std::int64_t> eval_every;        /* env steps between evaluations (default: every report) */ \
  config::Bounded<std::int64_t, 0, 100000> eval_episodes = 10;                                            \
  std::optional<std::int64_t> checkpoint_every;  /* env steps (default: every report) */                  \
  config::Bounded<std::int64_t, 1, 1000> keep_checkpoints = 3;                                            \
  std::optional<double> stop_at_eval_return;     /* end early once evaluation reaches this mean */        \
  bool keep_best = true;                         /* checkpoints/best.ckpt at the best evaluation */       \
  bool progress_bar = true;                      /* on a terminal; plain lines otherwise */             \
  /* seconds between progress lines inside a long update (a fit, planning, dreaming); 0: every step */   \
  config::Bounded<double, 0.0, 1e6> progress_interval = 10.0;

struct OnPolicyConfig {
  config::Bounded<std::int64_t, 1, 1000000000000> total_steps = 50000;
  config::Bounded<std::int64_t, 1, 1000000> rollout_steps = 50;  // T: steps per environment between updates
  ATHLETES_RUNNER_SCHEDULES
  std::int64_t rollout_length() const { return rollout_steps; }
};

struct OffPolicyConfig {
  config::Bounded<std::int64_t, 1, 1000000000000> total_steps = 50000;
  config::Bounded<std::int64_t, 1, 1000000> train_freq = 1;  // steps per environment between updates
  ATHLETES_RUNNER_SCHEDULES
  std::int64_t rollout_length() const { return train_freq; }
};

template <class Options>
class RolloutRunner final : public Runner {
 public:
  using Config = Options;

  RolloutRunner(const Config& c, BuildContext&)
      : config_(c),
        evaluation_(c.eval_every.value_or(c.report_every), c.eval_episodes),
        reporting_(c.report_every),
        checkpointing_(c.checkpoint_every.value_or(c.report_every), c.keep_checkpoints) {}

  // Wall seconds of the runner's phases since the last report (the metrics' runner.time.*).
  struct Phases {
    double update = 0, collect = 0, evaluate = 0, checkpoint = 0;
    void add_to(Metrics& row) {
      row["runner.time.update"] = update;
      row["runner.time.collect"] = collect;
      row["runner.time.evaluate"] = evaluate;
      row["runner.time.checkpoint"] = checkpoint;
      *this = {};
    }
  };
  static double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  RunOutcome run(RunContext& ctx) override {
    auto log = ctx.build.logger;
    wall_start_ = std::chrono::steady_clock::now();
    cpu_start_ = cpu_seconds();
    const std::int64_t B = ctx.env.spec().num_envs;
    Collector collector(ctx.env, config_.rollout_length(), ctx.build.device);
    RunOutcome outcome;
    if (ctx.resume && ctx.dir) {
      resume(ctx, collector);
    } else {
      collector.start(ctx.env.reset(ctx.run.config.seed), ctx.agent);
    }
    set_progress_interval(config_.progress_interval);
    bool policy_evaluated = false;   // the latest evaluation saw the current policy
    bool reached_threshold = false;  // stopped by stop_at_eval_return
    auto report_start = std::chrono::steady_clock::now();
    std::int64_t report_steps = 0;
    while (env_steps_ < config_.total_steps) {
      if (ctx.stop_requested && ctx.stop_requested->load()) {
        outcome.interrupted = true;
        log->warn("interrupted at {} env steps: writing a final checkpoint", env_steps_);
        break;
      }
      // Update on a full rollout.
      if (collector.rollout().full()) {
        const auto update_start = std::chrono::steady_clock::now();
        std::optional<Metrics> update = interruptible_update(ctx, collector);
        phases_.update += seconds_since(update_start);
        if (!update) {
          outcome.interrupted = true;
          break;  // the checkpoint holds the state before this update
        }
        collector.rollout().clear();
        policy_evaluated = false;
        release_free_memory();  // the free pages kept stay within their budget (allocator.hpp)
        std::string bad;
        if (!all_finite(*update, bad)) {
          log->error("non-finite value in '{}' at {} env steps: training stopped (no checkpoint of it is written)", bad, env_steps_);
          if (ctx.dir) ctx.dir->event("non_finite", *update, bad);
          outcome.non_finite = true;
          break;
        }
        reporting_.add_update(*update);
      }
      // Collect: one step of every sub-environment.
      const auto collect_start = std::chrono::steady_clock::now();
      const StepResult& result = collector.step(ctx.agent);
      phases_.collect += seconds_since(collect_start);
      env_steps_ += B;
      report_steps += B;
      reporting_.add_episodes(result);
      // Evaluate, report, checkpoint on their schedules.
      if (evaluation_.due(env_steps_)) {
        const auto evaluate_start = std::chrono::steady_clock::now();
        evaluation_.run(ctx, env_steps_);
        phases_.evaluate += seconds_since(evaluate_start);
        policy_evaluated = true;
        keep_if_best(ctx, collector, evaluation_.mean());
      }
      if (reporting_.due(env_steps_)) {
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - report_start).count();
        Metrics row = reporting_.row(env_steps_, secs, report_steps, evaluation_);
        phases_.add_to(row);
        report(ctx, row);
        report_start = std::chrono::steady_clock::now();
        report_steps = 0;
        const double eval = evaluation_.mean();
        if (config_.stop_at_eval_return && std::isfinite(eval) && eval >= *config_.stop_at_eval_return) {
          log->info("evaluation return {:.2f} reached {:.2f}: stopping", eval, *config_.stop_at_eval_return);
          reached_threshold = true;
          break;
        }
      }
      if (ctx.dir && checkpointing_.due(env_steps_)) {
        const auto checkpoint_start = std::chrono::steady_clock::now();
        checkpointing_.advance();
        checkpointing_.write(state(ctx, collector), *ctx.dir, env_steps_);
        phases_.checkpoint += seconds_since(checkpoint_start);
      }
    }
    if (!outcome.non_finite) {
      // The final evaluation, unless the run stopped on an evaluation of the very policy it ends with
      // (evaluating it again would only redraw its episodes, and could contradict the stop).
      if (config_.eval_episodes > 0 && !outcome.interrupted && !(reached_threshold && policy_evaluated)) {
        final_ = evaluation_.peek(ctx);  // the schedule's state stays as a longer run would have it
        keep_if_best(ctx, collector, final_->first);
      }
      if (ctx.dir && !(outcome.interrupted && interrupted_state_written_)) checkpointing_.write(state(ctx, collector), *ctx.dir, env_steps_);
    }
    const Cost cost = cost_so_far();
    const double wall = cost.wall_seconds;
    outcome.summary = {{"env_steps", static_cast<double>(env_steps_)},
                       {"episodes", static_cast<double>(reporting_.episodes())},
                       {"eval_return_mean", final_ ? final_->first : evaluation_.mean()},
                       {"eval_return_std", final_ ? final_->second : evaluation_.std()},
                       {"best_eval_return_mean", best_.mean()},
                       {"best_eval_env_steps", static_cast<double>(best_.env_steps())},
                       {"wall_seconds", wall},
                       {"cpu_seconds", cost.cpu_seconds},
                       {"interrupted", outcome.interrupted ? 1.0 : 0.0},
                       {"non_finite", outcome.non_finite ? 1.0 : 0.0}};
    if (ctx.dir) {
      ctx.dir->write_summary(outcome.summary);
      ctx.dir->event("end", outcome.summary);  // the learning curve is drawn by whoever asked for the run (train)
    }
    if (bar_drawn_) std::fputc('\n', stderr);
    log->info("finished: {} env steps, evaluation {:.2f} ± {:.2f}, {:.1f} s", env_steps_, outcome.summary["eval_return_mean"],
              outcome.summary["eval_return_std"], wall);
    return outcome;
  }

 private:
  // The agent's update on the collector's rollout. A long update runs interruptibly (see
  // kInterruptibleUpdateSeconds): on SIGINT inside it the state from before it is written as the
  // checkpoint and nullopt returned.
  std::optional<Metrics> interruptible_update(RunContext& ctx, Collector& collector) {
    UpdateContext context;
    context.progress = std::min(1.0, static_cast<double>(env_steps_) / static_cast<double>(config_.total_steps));
    const bool watch = ctx.dir && ctx.stop_requested && (last_update_seconds_ < 0 || last_update_seconds_ > kInterruptibleUpdateSeconds);
    TensorMap before;
    if (watch) before = state(ctx, collector);
    const auto start = std::chrono::steady_clock::now();
    try {
      InterruptibleScope scope(watch ? ctx.stop_requested : nullptr);
      Metrics m = ctx.agent.update(collector.rollout(), context);
      last_update_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return m;
    } catch (const Interrupted&) {
      ctx.build.logger->warn("interrupted inside an update at {} env steps: the checkpoint holds the state before it", env_steps_);
      checkpointing_.write(before, *ctx.dir, env_steps_);
      interrupted_state_written_ = true;
      return std::nullopt;
    }
  }

  // After an evaluation: the state is the best's when the evaluation beats every earlier one.
  void keep_if_best(RunContext& ctx, const Collector& collector, double evaluated) {
    if (!best_.improves(evaluated, env_steps_) || !ctx.dir || !config_.keep_best) return;
    BestKeeping::write(state(ctx, collector), *ctx.dir);
  }

  // Everything needed to continue exactly from the top of the loop.
  TensorMap state(RunContext& ctx, const Collector& collector) const {
    TensorMap s;
    s["checkpoint_format"] = at::scalar_tensor(kCheckpointFormat, at::kLong);
    ctx.agent.save(s, "agent.");
    ctx.env.save(s, "env.");
    collector.save(s, "collector.");
    s["runner.env_steps"] = at::scalar_tensor(env_steps_, at::kLong);
    evaluation_.save(s, "runner.evaluation.");
    reporting_.save(s, "runner.report.");
    checkpointing_.save(s, "runner.checkpoint.");
    best_.save(s, "runner.best.");
    const Cost cost = cost_so_far();
    s["runner.cost.wall_seconds"] = at::scalar_tensor(cost.wall_seconds, at::kDouble);
    s["runner.cost.cpu_seconds"] = at::scalar_tensor(cost.cpu_seconds, at::kDouble);
    return s;
  }

  // What the run has cost up to now, over every process that ran it: the seconds the state it
  // resumed from had cost, and this process's since. Work lost with a killed process (after its
  // last checkpoint) is not counted: it is done again, and counted, by the process that resumes.
  struct Cost {
    double wall_seconds = 0, cpu_seconds = 0;
  };
  Cost cost_so_far() const {
    return {cost_before_.wall_seconds + seconds_since(wall_start_), cost_before_.cpu_seconds + cpu_seconds() - cpu_start_};
  }

  void resume(RunContext& ctx, Collector& collector) {
    // The newest checkpoint that reads back whole: a torn newest one (a full disk, a lost machine)
    // is skipped with a warning for the older ones kept beside it.
    std::vector<std::filesystem::path> files;
    for (const auto& f : std::filesystem::directory_iterator(ctx.dir->checkpoint_dir()))
      if (is_step_checkpoint(f.path())) files.push_back(f.path());
    std::sort(files.rbegin(), files.rend());
    if (files.empty()) throw std::runtime_error("no checkpoint in " + ctx.dir->path().string() + " to resume from");
    std::filesystem::path file;
    TensorMap s;
    std::string skipped;
    for (const auto& f : files) {
      try {
        s = load_checkpoint(f);
        file = f;
        break;
      } catch (const std::runtime_error& e) {
        ctx.build.logger->warn("skipping {}: {}", f.filename().string(), e.what());
        skipped += std::string(skipped.empty() ? "" : "; ") + e.what();
      }
    }
    if (file.empty()) throw std::runtime_error("no readable checkpoint in " + ctx.dir->checkpoint_dir().string() + ": " + skipped);
    ctx.agent.load(s, "agent.");
    ctx.env.load(s, "env.");
    collector.load(s, "collector.");
    env_steps_ = require(s, "runner.env_steps").item<std::int64_t>();
    evaluation_.load(s, "runner.evaluation.");
    reporting_.load(s, "runner.report.");
    checkpointing_.load(s, "runner.checkpoint.");
    best_.load(s, "runner.best.");
    // (Checkpoints written before the cost was kept in them start the count at this process.)
    if (s.count("runner.cost.cpu_seconds"))
      cost_before_ = {require(s, "runner.cost.wall_seconds").item<double>(), require(s, "runner.cost.cpu_seconds").item<double>()};
    ctx.dir->truncate_after(static_cast<double>(env_steps_));
    ctx.build.logger->info("resumed from {} at {} env steps", file.string(), env_steps_);
  }

  void report(RunContext& ctx, const Metrics& row) {
    if (ctx.dir) {
      ctx.dir->append_metrics(row);
      ctx.dir->event("report", row);
    }
    auto get = [&](const char* k) { return row.count(k) ? row.at(k) : NAN; };
    const bool tty = config_.progress_bar && isatty(STDERR_FILENO);
    if (tty) {
      const double frac = std::min(1.0, static_cast<double>(env_steps_) / static_cast<double>(config_.total_steps.value));
      const int width = 30, filled = static_cast<int>(frac * width);
      std::fprintf(stderr, "\r[%s%s] %lld/%lld steps  return %.1f  eval %.1f  %.0f sps   ", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), static_cast<long long>(env_steps_),
                   static_cast<long long>(config_.total_steps.value), get("return_mean"), get("eval_return_mean"), get("sps"));
      bar_drawn_ = true;
    } else {
      ctx.build.logger->info("steps {} episodes {} return {:.2f} ± {:.2f} eval {:.2f}{} sps {:.0f}{}", env_steps_,
                             reporting_.episodes(), get("return_mean"), get("return_std"), get("eval_return_mean"),
                             loss_columns(row), get("sps"), time_columns(row));
    }
  }

  // Where the report's wall time went: the runner's phases, then the agent's own split of its
  // updates (its top-level time.* metrics: Dyna's fit, real update, planning rollout and update).
  static std::string time_columns(const Metrics& row) {
    std::string out = " time";
    for (const char* phase : {"update", "collect", "evaluate", "checkpoint"})
      if (const auto it = row.find(std::string("runner.time.") + phase); it != row.end()) out += fmt::format(" {} {:.1f}", phase, it->second);
    std::string agent;
    for (const auto& [k, v] : row)
      if (k.rfind("time.", 0) == 0) agent += fmt::format("{}{} {:.1f}", agent.empty() ? "" : " ", k.substr(5), v);
    return out + " s" + (agent.empty() ? "" : " (update: " + agent + " s)");
  }

  // The losses the run has, by their names: `actor_loss 0.01` for PPO, `model_free_agent.actor_loss`
  // inside Dyna (the real update's, the shallowest of the names that end so).
  static std::string loss_columns(const Metrics& row) {
    std::string out;
    for (const char* loss : {"actor_loss", "critic_loss"}) {
      const std::string suffix = std::string(".") + loss;
      const std::string* best = nullptr;
      for (const auto& [k, v] : row) {
        const bool match = k == loss || (k.size() > suffix.size() && k.compare(k.size() - suffix.size(), suffix.size(), suffix) == 0);
        if (match && (!best || k.size() < best->size())) best = &k;
      }
      if (best) out += fmt::format(" {} {:.4f}", *best, row.at(*best));
    }
    return out;
  }

  Config config_;
  Evaluation evaluation_;
  Reporting reporting_;
  Phases phases_;
  Checkpointing checkpointing_;
  BestKeeping best_;
  std::optional<std::pair<double, double>> final_;  // the final evaluation's {mean, std}
  std::int64_t env_steps_ = 0;
  std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();  // this process's part of the run
  double cpu_start_ = cpu_seconds();
  Cost cost_before_;  // the earlier processes' part (resume)
  double last_update_seconds_ = -1;  // none yet
  bool interrupted_state_written_ = false;
  bool bar_drawn_ = false;
};

using OnPolicy = RolloutRunner<OnPolicyConfig>;
using OffPolicy = RolloutRunner<OffPolicyConfig>;
ATHLETES_REGISTER(Runner, OnPolicy, "OnPolicy");
ATHLETES_REGISTER(Runner, OffPolicy, "OffPolicy");

}  // namespace athletes
