// The OnPolicy runner: collect, update, evaluate, report and checkpoint until `total_steps`
// (RLtools' loop steps, one behaviour each, in one readable loop).
#include <ATen/ATen.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "athletes/agent.hpp"
#include "athletes/allocator.hpp"
#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/environment.hpp"
#include "athletes/plot.hpp"
#include "athletes/registry.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/runner.hpp"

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

}  // namespace

class OnPolicy final : public Runner {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 1000000000000> total_steps = 50000;
    config::Bounded<std::int64_t, 1, 1000000000000> report_every = 1600;
    std::optional<std::int64_t> eval_every;        // env steps between evaluations (default: every report)
    config::Bounded<std::int64_t, 0, 100000> eval_episodes = 10;
    std::optional<std::int64_t> checkpoint_every;  // env steps (default: every report)
    config::Bounded<std::int64_t, 1, 1000> keep_checkpoints = 3;
    std::optional<double> stop_at_eval_return;     // end early once evaluation reaches this mean
    bool progress_bar = true;                      // on a terminal; plain lines otherwise
  };

  OnPolicy(const Config& c, BuildContext&) : config_(c) {}

  RunOutcome run(RunContext& ctx) override {
    auto log = ctx.build.logger;
    const auto wall_start = std::chrono::steady_clock::now();
    const double cpu_start = cpu_seconds();
    const std::int64_t B = ctx.env.spec().num_envs;
    const std::int64_t eval_every = config_.eval_every.value_or(config_.report_every);
    const std::int64_t checkpoint_every = config_.checkpoint_every.value_or(config_.report_every);
    RunOutcome outcome;
    StepResult result;
    bool resumed = false;
    if (ctx.resume && ctx.dir) {
      auto file = ctx.dir->latest_checkpoint();
      if (file.empty()) throw std::runtime_error("no checkpoint in " + ctx.dir->path().string() + " to resume from");
      const TensorMap state = load_tensor_map(file);
      ctx.agent.load(state, "agent.");
      ctx.env.load(state, "env.");
      result = load_result(state);
      const auto c = require(state, "runner.counters");
      env_steps_ = c[0].item<std::int64_t>();
      episodes_ = c[1].item<std::int64_t>();
      next_report_ = c[2].item<std::int64_t>();
      next_eval_ = c[3].item<std::int64_t>();
      next_checkpoint_ = c[4].item<std::int64_t>();
      evaluations_ = c[5].item<std::int64_t>();
      // What the next report row is made of: the last update's metrics, the episodes finished
      // since the last report and the last evaluation.
      const auto ev = require(state, "runner.last_eval");
      last_eval_mean_ = ev[0].item<double>();
      last_eval_std_ = ev[1].item<double>();
      auto to_vector = [](const at::Tensor& t) {
        auto c = t.contiguous();
        return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
      };
      returns_ = to_vector(require(state, "runner.returns"));
      lengths_ = to_vector(require(state, "runner.lengths"));
      for (const auto& [k, v] : state)
        if (k.rfind("runner.window.", 0) == 0) window_[k.substr(14)] = {v[0].item<double>(), v[1].item<double>()};
      if (state.count("runner.window_updates")) window_updates_ = state.at("runner.window_updates").item<std::int64_t>();
      ctx.dir->truncate_after(static_cast<double>(env_steps_));
      log->info("resumed from {} at {} env steps", file.string(), env_steps_);
      resumed = true;
    }
    if (!resumed) {
      result = ctx.env.reset(ctx.run.config.seed);
      next_report_ = config_.report_every;
      next_eval_ = eval_every;
      next_checkpoint_ = checkpoint_every;
    }
    UpdateContext update_context;
    Metrics last_update;
    auto& returns = returns_;
    auto& lengths = lengths_;
    auto& last_eval_mean = last_eval_mean_;
    auto& last_eval_std = last_eval_std_;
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
      at::Tensor action = ctx.agent.step(result);
      if (ctx.agent.ready()) {
        last_update = ctx.agent.update(update_context);
        policy_evaluated = false;
        release_free_memory();  // the resident size stays at one iteration's peak
        std::string bad;
        if (!all_finite(last_update, bad)) {
          log->error("non-finite value in '{}' at {} env steps: training stopped (no checkpoint of it is written)", bad, env_steps_);
          if (ctx.dir) ctx.dir->event("non_finite", last_update, bad);
          outcome.non_finite = true;
          break;
        }
        for (const auto& [k, v] : last_update) {
          window_[k].sum += v;
          window_[k].count += 1;
        }
        ++window_updates_;
      }
      result = ctx.env.step(action);
      env_steps_ += B;
      report_steps += B;
      collect_episodes(result, returns, lengths);
      if (env_steps_ >= next_eval_ && config_.eval_episodes > 0) {
        auto [m, s] = evaluate(ctx);
        last_eval_mean = m;
        last_eval_std = s;
        policy_evaluated = true;
        next_eval_ += eval_every;
      }
      if (env_steps_ >= next_report_) {
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - report_start).count();
        Metrics row = window_metrics();
        row["env_steps"] = static_cast<double>(env_steps_);
        row["episodes"] = static_cast<double>(episodes_);
        row["return_mean"] = mean(returns);
        row["return_std"] = stddev(returns);
        row["episode_length"] = mean(lengths);
        row["sps"] = secs > 0 ? static_cast<double>(report_steps) / secs : 0;
        row["eval_return_mean"] = last_eval_mean;
        row["eval_return_std"] = last_eval_std;
        report(ctx, row);
        returns.clear();
        lengths.clear();
        report_start = std::chrono::steady_clock::now();
        report_steps = 0;
        next_report_ += config_.report_every;
        if (config_.stop_at_eval_return && std::isfinite(last_eval_mean) && last_eval_mean >= *config_.stop_at_eval_return) {
          log->info("evaluation return {:.2f} reached {:.2f}: stopping", last_eval_mean, *config_.stop_at_eval_return);
          reached_threshold = true;
          break;
        }
      }
      if (ctx.dir && env_steps_ >= next_checkpoint_) {
        next_checkpoint_ += checkpoint_every;
        checkpoint(ctx, result);
      }
    }
    if (!outcome.non_finite) {
      // The final evaluation, unless the run stopped on an evaluation of the very policy it ends with
      // (evaluating it again would only redraw its episodes, and could contradict the stop).
      if (config_.eval_episodes > 0 && !outcome.interrupted && !(reached_threshold && policy_evaluated)) {
        auto [m, s] = evaluate(ctx);
        last_eval_mean = m;
        last_eval_std = s;
      }
      if (ctx.dir) checkpoint(ctx, result);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    outcome.summary = {{"env_steps", static_cast<double>(env_steps_)},
                       {"episodes", static_cast<double>(episodes_)},
                       {"eval_return_mean", last_eval_mean},
                       {"eval_return_std", last_eval_std},
                       {"wall_seconds", wall},
                       {"cpu_seconds", cpu_seconds() - cpu_start},
                       {"interrupted", outcome.interrupted ? 1.0 : 0.0},
                       {"non_finite", outcome.non_finite ? 1.0 : 0.0}};
    if (ctx.dir) {
      ctx.dir->write_summary(outcome.summary);
      ctx.dir->event("end", outcome.summary);
      try {
        plot_learning_curves({ctx.dir->path()}, ctx.dir->file("learning_curve.png"));
      } catch (const std::exception& e) {
        log->warn("no learning curve drawn: {}", e.what());
      }
    }
    if (bar_drawn_) std::fputc('\n', stderr);
    log->info("finished: {} env steps, evaluation {:.2f} ± {:.2f}, {:.1f} s", env_steps_, last_eval_mean, last_eval_std, wall);
    return outcome;
  }

 private:
  void collect_episodes(const StepResult& r, std::vector<double>& returns, std::vector<double>& lengths) {
    const auto done = r.terminated.logical_or(r.truncated);
    const bool* d = done.data_ptr<bool>();
    const double* ret = r.episode_return.data_ptr<double>();
    const std::int64_t* len = r.episode_length.data_ptr<std::int64_t>();
    for (std::int64_t i = 0; i < done.numel(); ++i)
      if (d[i]) {
        returns.push_back(ret[i]);
        lengths.push_back(static_cast<double>(len[i]));
        ++episodes_;
      }
  }

  // Deterministic episodes on a fresh copy of the environment with its registered time limit.
  std::pair<double, double> evaluate(RunContext& ctx) {
    if (!eval_env_) {
      config::Node node = ctx.run.config.env.to_node();
      node.erase("max_episode_steps");
      if (node.find("num_envs")) node.set("num_envs", config::Node::scalar(std::to_string(config_.eval_episodes.value)));
      auto spec = Spec<Environment>::from_node(node, "env");
      BuildContext b = ctx.build.child("evaluation");
      eval_env_ = spec.build(b);
    }
    const std::int64_t B = eval_env_->spec().num_envs;
    StepResult r = eval_env_->reset(ctx.run.config.seed + 1000003ULL * static_cast<std::uint64_t>(++evaluations_));
    std::vector<double> finished(static_cast<std::size_t>(B), NAN);
    std::int64_t remaining = B;
    while (remaining > 0) {
      r = eval_env_->step(ctx.agent.act(r.observation, true));
      const auto done = r.terminated.logical_or(r.truncated);
      for (std::int64_t i = 0; i < B; ++i)
        if (done[i].item<bool>() && std::isnan(finished[i])) {
          finished[i] = r.episode_return[i].item<double>();
          --remaining;
        }
    }
    return {mean(finished), stddev(finished)};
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
      ctx.build.logger->info("steps {} episodes {} return {:.2f} ± {:.2f} eval {:.2f} actor_loss {:.4f} critic_loss {:.4f} sps {:.0f}",
                             env_steps_, episodes_, get("return_mean"), get("return_std"), get("eval_return_mean"),
                             get("actor_loss"), get("critic_loss"), get("sps"));
    }
  }

  void checkpoint(RunContext& ctx, const StepResult& result) {
    TensorMap state;
    ctx.agent.save(state, "agent.");
    ctx.env.save(state, "env.");
    state["runner.counters"] = at::tensor({env_steps_, episodes_, next_report_, next_eval_, next_checkpoint_, evaluations_}, at::kLong);
    state["runner.last_eval"] = at::tensor({last_eval_mean_, last_eval_std_}, at::kDouble);
    state["runner.returns"] = at::tensor(returns_, at::kDouble);
    state["runner.lengths"] = at::tensor(lengths_, at::kDouble);
    for (const auto& [k, w] : window_) state["runner.window." + k] = at::tensor({w.sum, w.count}, at::kDouble);
    state["runner.window_updates"] = at::scalar_tensor(window_updates_, at::kLong);
    state["result.observation"] = result.observation.clone();
    state["result.reward"] = result.reward.clone();
    state["result.terminated"] = result.terminated.clone();
    state["result.truncated"] = result.truncated.clone();
    state["result.final_observation"] = result.final_observation.clone();
    state["result.episode_return"] = result.episode_return.clone();
    state["result.episode_length"] = result.episode_length.clone();
    if (result.state.defined()) state["result.state"] = result.state.clone();
    if (result.final_state.defined()) state["result.final_state"] = result.final_state.clone();
    char name[64];
    std::snprintf(name, sizeof name, "step-%012lld.ckpt", static_cast<long long>(env_steps_));
    save_tensor_map(state, ctx.dir->checkpoint_dir() / name);
    // Keep the newest few.
    std::vector<std::filesystem::path> all;
    for (const auto& f : std::filesystem::directory_iterator(ctx.dir->checkpoint_dir()))
      if (f.path().extension() == ".ckpt") all.push_back(f.path());
    std::sort(all.begin(), all.end());
    while (static_cast<std::int64_t>(all.size()) > config_.keep_checkpoints) {
      std::filesystem::remove(all.front());
      all.erase(all.begin());
    }
  }

  static StepResult load_result(const TensorMap& s) {
    StepResult r;
    r.observation = require(s, "result.observation");
    r.reward = require(s, "result.reward");
    r.terminated = require(s, "result.terminated");
    r.truncated = require(s, "result.truncated");
    r.final_observation = require(s, "result.final_observation");
    r.episode_return = require(s, "result.episode_return");
    r.episode_length = require(s, "result.episode_length");
    if (auto it = s.find("result.state"); it != s.end()) r.state = it->second;
    if (auto it = s.find("result.final_state"); it != s.end()) r.final_state = it->second;
    return r;
  }

  static double mean(const std::vector<double>& v) {
    if (v.empty()) return NAN;
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  }
  static double stddev(const std::vector<double>& v) {
    if (v.empty()) return NAN;
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size()));
  }

  Config config_;
  std::unique_ptr<Environment> eval_env_;
  std::int64_t env_steps_ = 0, episodes_ = 0, next_report_ = 0, next_eval_ = 0, next_checkpoint_ = 0, evaluations_ = 0;
  // The updates since the last report: a row shows their mean (times: their sum, so that the
  // rows of a run add up to its totals) and their count, not just the last one's.
  // (A metric some updates lack, planning's when the gate skipped it, is averaged over those
  // that have it.)
  struct Accumulated {
    double sum = 0, count = 0;
  };
  std::map<std::string, Accumulated> window_;
  std::int64_t window_updates_ = 0;

  Metrics window_metrics() {
    Metrics row;
    if (window_updates_ == 0) return row;
    for (const auto& [k, w] : window_) {
      const bool time = k.rfind("time.", 0) == 0 || k.find(".time.") != std::string::npos;
      row[k] = time ? w.sum : w.sum / w.count;
    }
    row["updates"] = static_cast<double>(window_updates_);
    window_.clear();
    window_updates_ = 0;
    return row;
  }
  std::vector<double> returns_, lengths_;  // episodes finished since the last report
  double last_eval_mean_ = NAN, last_eval_std_ = NAN;
  bool bar_drawn_ = false;
};

ATHLETES_REGISTER(Runner, OnPolicy, "OnPolicy");

}  // namespace athletes
