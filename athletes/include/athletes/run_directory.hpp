#pragma once
// A run's folder: config.yaml (the resolved config), metrics.csv, events.jsonl, train.log,
// checkpoints/ and summary.json. Every file that is replaced is replaced atomically.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "athletes/metrics.hpp"

namespace athletes {

/// Whether `file` is one of the step checkpoints the runner writes and prunes (step-*.ckpt).
bool is_step_checkpoint(const std::filesystem::path& file);

class RunDirectory {
 public:
  /// Creates `path` (which must not exist or be empty), or reopens it when `resume`.
  RunDirectory(std::filesystem::path path, bool resume);

  /// runs/<config name>-<YYYYmmdd-HHMMSS>
  static std::filesystem::path default_path(const std::filesystem::path& config_file);

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }
  std::filesystem::path checkpoint_dir() const { return path_ / "checkpoints"; }
  /// The newest complete step checkpoint (checkpoints/step-*.ckpt), or empty.
  std::filesystem::path latest_checkpoint() const;
  /// checkpoints/best.ckpt: the state at the best evaluation (it may not exist).
  std::filesystem::path best_checkpoint() const { return checkpoint_dir() / "best.ckpt"; }
  /// `last` (latest_checkpoint), `best` (best_checkpoint) or a checkpoint file's path; throws
  /// naming what is missing.
  std::filesystem::path checkpoint(const std::string& which) const;

  void write_config(const std::string& yaml) const;
  /// Appends a row to metrics.csv; the header is the keys of the first row (later new keys are
  /// appended as empty in earlier rows' header order: the header is fixed by the first row).
  void append_metrics(const Metrics& row);
  /// Appends one JSON object per line to events.jsonl.
  void event(const std::string& type, const Metrics& values, const std::string& message = "");
  void write_summary(const Metrics& summary) const;
  /// On resume: drop metrics rows and events written after the checkpoint's step.
  void truncate_after(double env_steps);

 private:
  std::filesystem::path path_;
  std::vector<std::string> columns_;
};

std::string to_json(const Metrics& m);

}  // namespace athletes
