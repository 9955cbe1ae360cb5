#pragma once
// Replays transitions recorded from a reference simulator through a registered environment and
// measures the largest error per column: the golden CSV formats `setstate_*` (one-step cases from
// set states), `traj_*` (trajectories, started from a seed or from their first state) and
// `resets_*` (the state and observation after reset(seed)). The tool for porting an environment.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace athletes {

struct ColumnCheck {
  std::string column;
  bool float32 = false;      // compared in float32 ulps (observations)
  double max_abs_error = 0;
  double max_rel_error = 0;  // |a - b| / max(|b|, 1e-300)
  double max_ulps = 0;       // float32 columns
  std::int64_t worst_row = -1;
  std::int64_t failures = 0;  // values beyond tolerance
};

struct CheckReport {
  std::string kind;  // "setstate", "trajectory" or "resets"
  std::int64_t rows = 0;
  std::vector<ColumnCheck> columns;
  std::int64_t flag_mismatches = 0;  // terminated / truncated
  std::vector<std::string> flag_mismatch_rows;
  bool passed() const;
  std::string table() const;
};

struct CheckOptions {
  double rel_tolerance = 1e-12;         // float64 columns: pass within this relative error...
  std::optional<double> abs_tolerance;  // ...or this absolute one (default: the environment's stated one)
  double ulp_tolerance = 1;             // float32 columns
};

/// `env` is a registered Environment name; it is built with num_envs 1, autoreset off and the
/// gymnasium observation layout. Throws std::runtime_error on a malformed file.
CheckReport check_environment(const std::string& env, const std::filesystem::path& csv, const CheckOptions& options = {});

}  // namespace athletes
