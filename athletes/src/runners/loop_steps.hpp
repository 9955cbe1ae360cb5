#pragma once
// The training loop's steps besides collecting and updating (RLtools' loop steps): each keeps
// its own schedule and state and saves it under its own named keys.
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "athletes/metrics.hpp"
#include "athletes/tensor_map.hpp"

namespace athletes {

class Agent;
class Environment;
class RunDirectory;
struct RunContext;
struct StepResult;

/// Deterministic episodes of the current policy on a fresh copy of the environment with its
/// registered time limit, every `every` env steps.
class Evaluation {
 public:
  Evaluation(std::int64_t every, std::int64_t episodes) : every_(every), episodes_(episodes), next_(every) {}
  bool due(std::int64_t env_steps) const { return episodes_ > 0 && env_steps >= next_; }
  /// Evaluates now (whether due or not); a due evaluation also moves the schedule on.
  void run(RunContext& ctx, std::int64_t env_steps);
  /// The episodes the next evaluation would run, without moving the schedule or changing mean():
  /// a run's final evaluation, so that a run resumed with a larger budget evaluates as an
  /// uninterrupted longer one. Returns {mean, std}.
  std::pair<double, double> peek(RunContext& ctx);
  double mean() const { return mean_; }
  double std() const { return std_; }
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  std::pair<double, double> episodes(RunContext& ctx, std::int64_t count);
  std::int64_t every_, episodes_, next_, count_ = 0;
  double mean_ = NAN, std_ = NAN;
  std::unique_ptr<Environment> env_;
};

/// A metrics row every `every` env steps: the episodes finished since the last row and every
/// update's metrics averaged (times summed, so that the rows of a run add up to its totals).
class Reporting {
 public:
  explicit Reporting(std::int64_t every) : every_(every), next_(every) {}
  void add_episodes(const StepResult& r);
  void add_update(const Metrics& m);
  bool due(std::int64_t env_steps) const { return env_steps >= next_; }
  /// The row for now; starts the next window.
  Metrics row(std::int64_t env_steps, double seconds, std::int64_t steps_in_window, const Evaluation& evaluation);
  std::int64_t episodes() const { return episodes_; }
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  struct Accumulated {
    double sum = 0, count = 0;
  };
  std::int64_t every_, next_, episodes_ = 0, updates_ = 0;
  std::vector<double> returns_, lengths_;  // episodes finished since the last row
  at::Tensor ended_;                        // episodes_ended()'s buffer (not state)
  // A metric some updates lack (planning's, when the gate skipped it) is averaged over those that have it.
  std::map<std::string, Accumulated> window_;
};

/// Checkpoints every `every` env steps, the newest `keep` kept.
class Checkpointing {
 public:
  Checkpointing(std::int64_t every, std::int64_t keep) : every_(every), keep_(keep), next_(every) {}
  bool due(std::int64_t env_steps) const { return env_steps >= next_; }
  void advance() { next_ += every_; }
  /// Writes `state` atomically as the checkpoint of `env_steps`.
  void write(const TensorMap& state, const RunDirectory& dir, std::int64_t env_steps) const;
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  std::int64_t every_, keep_, next_;
};

/// The best evaluation so far and its step (SB3's EvalCallback): `checkpoints/best.ckpt` holds
/// the whole state at that evaluation, so `--checkpoint best` gives its policy.
class BestKeeping {
 public:
  /// Whether `mean` (an evaluation at `env_steps`) beats every earlier one; then it is the best.
  bool improves(double mean, std::int64_t env_steps);
  double mean() const { return mean_; }
  std::int64_t env_steps() const { return env_steps_; }
  /// Writes `state` atomically as checkpoints/best.ckpt.
  static void write(const TensorMap& state, const RunDirectory& dir);
  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  double mean_ = NAN;
  std::int64_t env_steps_ = -1;
};

double mean_of(const std::vector<double>& v);
double stddev_of(const std::vector<double>& v);

}  // namespace athletes
