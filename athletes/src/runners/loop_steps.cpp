#include "loop_steps.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <cstdio>
#include <tuple>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/environment.hpp"
#include "athletes/registry.hpp"
#include "athletes/rollout.hpp"
#include "athletes/run_config.hpp"
#include "athletes/run_directory.hpp"
#include "athletes/runner.hpp"
#include "athletes/spec.hpp"

namespace athletes {
namespace {

std::vector<double> to_vector(const at::Tensor& t) {
  auto c = t.to(at::kDouble).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}
std::int64_t integer(const TensorMap& in, const std::string& key) { return require(in, key).item<std::int64_t>(); }
double real(const TensorMap& in, const std::string& key) { return require(in, key).item<double>(); }
at::Tensor scalar(std::int64_t v) { return at::scalar_tensor(v, at::kLong); }
at::Tensor scalar(double v) { return at::scalar_tensor(v, at::kDouble); }

}  // namespace

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double stddev_of(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

// ---- evaluation -----------------------------------------------------------------------------------

void Evaluation::run(RunContext& ctx, std::int64_t env_steps) {
  std::tie(mean_, std_) = episodes(ctx, ++count_);
  if (due(env_steps)) next_ += every_;
}

std::pair<double, double> Evaluation::peek(RunContext& ctx) { return episodes(ctx, count_ + 1); }

std::pair<double, double> Evaluation::episodes(RunContext& ctx, std::int64_t count) {
  if (!env_) {
    config::Node node = ctx.run.config.env.to_node();
    node.erase("max_episode_steps");
    if (node.find("num_envs")) node.set("num_envs", config::Node::scalar(std::to_string(episodes_)));
    auto spec = Spec<Environment>::from_node(node, "env");
    BuildContext b = ctx.build.child("evaluation");
    env_ = spec.build(b);
  }
  const std::int64_t B = env_->spec().num_envs;
  StepResult r = env_->reset(ctx.run.config.seed + 1000003ULL * static_cast<std::uint64_t>(count));
  std::vector<double> finished(static_cast<std::size_t>(B), NAN);
  std::int64_t remaining = B;
  while (remaining > 0) {
    set_acting_policy(*env_, ctx.agent.actor());  // a full-mode surrogate's dynamics contain the actor
    r = env_->step(ctx.agent.act_deterministic(r.observation));
    const auto done = r.terminated.logical_or(r.truncated).contiguous();
    const bool* d = done.data_ptr<bool>();
    const auto returns = r.episode_return.contiguous();
    for (std::int64_t i = 0; i < B; ++i)
      if (d[i] && std::isnan(finished[i])) {
        finished[i] = returns.data_ptr<double>()[i];
        --remaining;
      }
  }
  return {mean_of(finished), stddev_of(finished)};
}

void Evaluation::save(TensorMap& out, const std::string& p) const {
  out[p + "next"] = scalar(next_);
  out[p + "count"] = scalar(count_);
  out[p + "mean"] = scalar(mean_);
  out[p + "std"] = scalar(std_);
}

void Evaluation::load(const TensorMap& in, const std::string& p) {
  next_ = integer(in, p + "next");
  count_ = integer(in, p + "count");
  mean_ = real(in, p + "mean");
  std_ = real(in, p + "std");
}

// ---- reporting ------------------------------------------------------------------------------------

void Reporting::add_episodes(const StepResult& r) {
  const bool* done = episodes_ended(r, ended_).data_ptr<bool>();
  const double* ret = r.episode_return.data_ptr<double>();
  const std::int64_t* len = r.episode_length.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < ended_.numel(); ++i)
    if (done[i]) {
      returns_.push_back(ret[i]);
      lengths_.push_back(static_cast<double>(len[i]));
      ++episodes_;
    }
}

void Reporting::add_update(const Metrics& m) {
  for (const auto& [k, v] : m) {
    window_[k].sum += v;
    window_[k].count += 1;
  }
  ++updates_;
}

Metrics Reporting::row(std::int64_t env_steps, double seconds, std::int64_t steps_in_window, const Evaluation& evaluation) {
  Metrics row;
  if (updates_ > 0) {
    for (const auto& [k, w] : window_) {
      const bool time = k.rfind("time.", 0) == 0 || k.find(".time.") != std::string::npos;
      row[k] = time ? w.sum : w.sum / w.count;
    }
    row["updates"] = static_cast<double>(updates_);
  }
  row["env_steps"] = static_cast<double>(env_steps);
  row["episodes"] = static_cast<double>(episodes_);
  row["return_mean"] = mean_of(returns_);
  row["return_std"] = stddev_of(returns_);
  row["episode_length"] = mean_of(lengths_);
  row["sps"] = seconds > 0 ? static_cast<double>(steps_in_window) / seconds : 0;
  row["eval_return_mean"] = evaluation.mean();
  row["eval_return_std"] = evaluation.std();
  window_.clear();
  updates_ = 0;
  returns_.clear();
  lengths_.clear();
  next_ += every_;
  return row;
}

void Reporting::save(TensorMap& out, const std::string& p) const {
  out[p + "next"] = scalar(next_);
  out[p + "episodes"] = scalar(episodes_);
  out[p + "updates"] = scalar(updates_);
  out[p + "returns"] = at::tensor(returns_, at::kDouble);
  out[p + "lengths"] = at::tensor(lengths_, at::kDouble);
  for (const auto& [k, w] : window_) out[p + "window." + k] = at::tensor({w.sum, w.count}, at::kDouble);
}

void Reporting::load(const TensorMap& in, const std::string& p) {
  next_ = integer(in, p + "next");
  episodes_ = integer(in, p + "episodes");
  updates_ = integer(in, p + "updates");
  returns_ = to_vector(require(in, p + "returns"));
  lengths_ = to_vector(require(in, p + "lengths"));
  window_.clear();
  const std::string w = p + "window.";
  for (auto it = in.lower_bound(w); it != in.end() && it->first.rfind(w, 0) == 0; ++it)
    window_[it->first.substr(w.size())] = {it->second[0].item<double>(), it->second[1].item<double>()};
}

// ---- checkpointing --------------------------------------------------------------------------------

void Checkpointing::write(const TensorMap& state, const RunDirectory& dir, std::int64_t env_steps) const {
  char name[64];
  std::snprintf(name, sizeof name, "step-%012lld.ckpt", static_cast<long long>(env_steps));
  save_tensor_map(state, dir.checkpoint_dir() / name);
  // Keep the newest few (best.ckpt is BestKeeping's).
  std::vector<std::filesystem::path> all;
  for (const auto& f : std::filesystem::directory_iterator(dir.checkpoint_dir()))
    if (is_step_checkpoint(f.path())) all.push_back(f.path());
  std::sort(all.begin(), all.end());
  while (static_cast<std::int64_t>(all.size()) > keep_) {
    std::filesystem::remove(all.front());
    all.erase(all.begin());
  }
}

void Checkpointing::save(TensorMap& out, const std::string& p) const { out[p + "next"] = scalar(next_); }
void Checkpointing::load(const TensorMap& in, const std::string& p) { next_ = integer(in, p + "next"); }

// ---- the best policy ------------------------------------------------------------------------------

bool BestKeeping::improves(double mean, std::int64_t env_steps) {
  if (!std::isfinite(mean) || (std::isfinite(mean_) && mean <= mean_)) return false;
  mean_ = mean;
  env_steps_ = env_steps;
  return true;
}

void BestKeeping::write(const TensorMap& state, const RunDirectory& dir) { save_tensor_map(state, dir.best_checkpoint()); }

void BestKeeping::save(TensorMap& out, const std::string& p) const {
  out[p + "mean"] = scalar(mean_);
  out[p + "env_steps"] = scalar(env_steps_);
}

void BestKeeping::load(const TensorMap& in, const std::string& p) {
  // Checkpoints written before the best was kept have none: the best starts afresh.
  if (in.find(p + "mean") == in.end()) return;
  mean_ = real(in, p + "mean");
  env_steps_ = integer(in, p + "env_steps");
}

}  // namespace athletes
