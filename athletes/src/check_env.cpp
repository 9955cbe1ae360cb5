#include "athletes/check_env.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/csv.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/spec.hpp"

namespace athletes {
namespace {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

Csv read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + " is empty");
  csv.header = split_csv_line(line);
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto cells = split_csv_line(line);
    if (cells.size() != csv.header.size())
      throw std::runtime_error(file.string() + ":" + std::to_string(csv.rows.size() + 2) + ": expected " +
                               std::to_string(csv.header.size()) + " cells, found " + std::to_string(cells.size()));
    csv.rows.push_back(std::move(cells));
  }
  return csv;
}

double number(const std::string& s, const std::string& where) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != 0) throw std::runtime_error(where + ": '" + s + "' is not a number");
  return v;
}

double float32_ulps(float a, float b) {
  if (a == b) return 0;
  if (std::isnan(a) || std::isnan(b)) return HUGE_VAL;
  auto ordered = [](float f) {
    std::int32_t i;
    std::memcpy(&i, &f, 4);
    return i < 0 ? static_cast<std::int64_t>(INT32_MIN) - i : static_cast<std::int64_t>(i);
  };
  return static_cast<double>(std::llabs(ordered(a) - ordered(b)));
}

class Checker {
 public:
  Checker(const CheckOptions& o, double abs_tolerance) : options_(o), abs_tolerance_(abs_tolerance) {}

  void compare(const std::string& column, bool float32, double got, double want, std::int64_t row) {
    auto [it, fresh] = index_.try_emplace(column, columns_.size());
    if (fresh) columns_.push_back(ColumnCheck{column, float32});
    ColumnCheck& c = columns_[it->second];
    const double abs_err = std::abs(got - want);
    const double rel_err = got == want ? 0 : abs_err / std::max(std::abs(want), 1e-300);
    bool bad;
    if (float32) {
      const double ulps = float32_ulps(static_cast<float>(got), static_cast<float>(want));
      if (ulps > c.max_ulps) {
        c.max_ulps = ulps;
        c.worst_row = row;
      }
      bad = ulps > options_.ulp_tolerance;
    } else {
      if (rel_err > c.max_rel_error) c.worst_row = row;
      bad = !(rel_err <= options_.rel_tolerance || abs_err <= abs_tolerance_);
    }
    c.max_abs_error = std::max(c.max_abs_error, abs_err);
    c.max_rel_error = std::max(c.max_rel_error, rel_err);
    if (bad) ++c.failures;
  }

  void flag(const std::string& name, bool got, bool want, std::int64_t row, CheckReport& report) {
    if (got == want) return;
    ++report.flag_mismatches;
    if (report.flag_mismatch_rows.size() < 20)
      report.flag_mismatch_rows.push_back("row " + std::to_string(row) + ": " + name + " is " + (got ? "1" : "0") +
                                          ", expected " + (want ? "1" : "0"));
  }

  std::vector<ColumnCheck> take() { return std::move(columns_); }

 private:
  CheckOptions options_;
  double abs_tolerance_;
  std::vector<ColumnCheck> columns_;
  std::map<std::string, std::size_t> index_;
};

std::unique_ptr<Environment> build_single(const std::string& name) {
  config::Node body = config::parse_yaml("num_envs: 1\nautoreset: false\nobservation: gymnasium\n", "<check-env>");
  const auto& entry = registry<Environment>().get(name);
  Spec<Environment> spec(name, entry.decode(body, "env"));
  BuildContext ctx;
  ctx.logger = logger();
  return spec.build(ctx);
}

/// The action of a row: one `action` column (Discrete or a 1-D Box) or `action_0..action_{U-1}`.
std::vector<int> action_columns(const Csv& csv, const EnvironmentSpec& spec, const std::string& file) {
  if (csv.col("action") >= 0) return {csv.col("action")};
  std::vector<int> cols;
  for (std::int64_t k = 0; k < spec.action_space.flat_size(); ++k) {
    cols.push_back(csv.col("action_" + std::to_string(k)));
    if (cols.back() < 0) throw std::runtime_error(file + " has no column action or action_" + std::to_string(k));
  }
  return cols;
}

at::Tensor action_tensor(const EnvironmentSpec& spec, const std::vector<std::string>& row, const std::vector<int>& cols,
                         const std::string& where) {
  if (spec.action_space.is_discrete()) return at::full({1}, static_cast<std::int64_t>(number(row[cols[0]], where)), at::kLong);
  at::Tensor a = at::empty({1, static_cast<std::int64_t>(cols.size())}, at::kFloat);
  for (std::size_t k = 0; k < cols.size(); ++k) a[0][static_cast<std::int64_t>(k)] = static_cast<float>(number(row[cols[k]], where));
  return a;
}

/// The column of observation element k: `<prefix><name>` or, failing that, `<prefix><k>`.
std::vector<int> observation_columns(const Csv& csv, const EnvironmentSpec& spec, const std::string& prefix,
                                     const std::string& file) {
  std::vector<int> cols;
  for (std::size_t k = 0; k < spec.observation_names.size(); ++k) {
    int c = csv.col(prefix + spec.observation_names[k]);
    if (c < 0) c = csv.col(prefix + std::to_string(k));
    if (c < 0) throw std::runtime_error(file + " has no column " + prefix + spec.observation_names[k] + " or " + prefix + std::to_string(k));
    cols.push_back(c);
  }
  return cols;
}

/// A reference simulator that kept float64 observations (MuJoCo) writes values no float32 holds;
/// one that kept float32 (classic control) writes only float32 values.
bool holds_float64(const Csv& csv, int col) {
  for (const auto& row : csv.rows) {
    const double v = std::strtod(row[col].c_str(), nullptr);
    if (std::isfinite(v) && static_cast<double>(static_cast<float>(v)) != v) return true;
  }
  return false;
}

}  // namespace

bool CheckReport::passed() const {
  if (flag_mismatches > 0) return false;
  for (const auto& c : columns)
    if (c.failures > 0) return false;
  return rows > 0;
}

std::string CheckReport::table() const {
  std::ostringstream out;
  out << kind << ": " << rows << " rows, " << flag_mismatches << " mismatched flags\n";
  out << std::left << std::setw(26) << "column" << std::setw(9) << "type" << std::setw(14) << "max |error|"
      << std::setw(14) << "max rel" << std::setw(10) << "max ulps" << std::setw(10) << "failures" << "worst row\n";
  for (const auto& c : columns) {
    out << std::left << std::setw(26) << c.column << std::setw(9) << (c.float32 ? "float32" : "float64") << std::setw(14)
        << std::setprecision(3) << c.max_abs_error << std::setw(14) << c.max_rel_error << std::setw(10)
        << (c.float32 ? std::to_string(static_cast<long long>(c.max_ulps)) : std::string("-")) << std::setw(10)
        << c.failures << c.worst_row << "\n";
  }
  for (const auto& m : flag_mismatch_rows) out << "  " << m << "\n";
  return out.str();
}

CheckReport check_environment(const std::string& env_name, const std::filesystem::path& file, const CheckOptions& options) {
  const Csv csv = read_csv(file);
  auto env = build_single(env_name);
  const EnvironmentSpec& spec = env->spec();
  const std::string where_file = file.string();
  if (spec.state_names.empty()) throw std::runtime_error(env_name + " declares no state names to check against");
  const auto N = static_cast<std::int64_t>(spec.state_names.size());
  Checker checker(options, options.abs_tolerance.value_or(spec.reference_abs_tolerance));
  CheckReport report;
  auto state_of = [&](const std::vector<std::string>& row, const std::vector<int>& cols, std::int64_t r) {
    at::Tensor x = at::empty({1, N}, at::kDouble);
    for (std::int64_t k = 0; k < N; ++k) x[0][k] = number(row[cols[k]], where_file + " row " + std::to_string(r));
    return x;
  };
  auto columns_for = [&](const std::string& prefix) {
    std::vector<int> cols;
    for (const auto& n : spec.state_names) {
      cols.push_back(csv.col(prefix + n));
      if (cols.back() < 0) throw std::runtime_error(where_file + " has no column " + prefix + n + " for " + env_name);
    }
    return cols;
  };
  // Observations: the environment's float32 ones in ulps; where the reference kept float64, also
  // the float64 observation of the state (the Physics' observe) at the float64 tolerance.
  const auto physics = physics_of(*env);
  auto compare_observation = [&](const std::string& prefix, const std::vector<int>& cols, const std::vector<bool>& wide,
                                 const StepResult& res, const std::vector<std::string>& row, std::int64_t where) {
    const float* obs = res.observation.data_ptr<float>();
    at::Tensor obs64;
    for (std::size_t k = 0; k < cols.size(); ++k) {
      const double want = number(row[cols[k]], "obs");
      const std::string name = prefix + spec.observation_names[k];
      checker.compare(wide[k] ? name + ":float32" : name, true, obs[k], want, where);
      if (wide[k] && physics) {
        if (!obs64.defined()) obs64 = physics->observe(physical(*env).state()).contiguous();
        checker.compare(name, false, obs64.data_ptr<double>()[k], want, where);
      }
    }
  };
  auto wide_columns = [&](const std::vector<int>& cols) {
    std::vector<bool> wide;
    for (int c : cols) wide.push_back(holds_float64(csv, c));
    return wide;
  };

  const int seed_col = csv.col("seed"), episode_col = csv.col("episode"), step_col = csv.col("step");
  if (seed_col >= 0 && step_col < 0 && csv.col("reward") < 0) {
    // resets_*: the state and observation right after reset(seed).
    report.kind = "resets";
    const auto s0_cols = columns_for("s0_");
    const auto obs_cols = observation_columns(csv, spec, "obs0_", where_file);
    const auto wide = wide_columns(obs_cols);
    for (std::size_t r = 0; r < csv.rows.size(); ++r) {
      const auto& row = csv.rows[r];
      const auto where = static_cast<std::int64_t>(r) + 2;
      StepResult res = env->reset(static_cast<std::uint64_t>(number(row[seed_col], "seed")));
      at::Tensor x = physical(*env).state();
      for (std::int64_t k = 0; k < N; ++k)
        checker.compare("s0_" + spec.state_names[k], false, x[0][k].item<double>(), number(row[s0_cols[k]], "state"), where);
      compare_observation("obs0_", obs_cols, wide, res, row, where);
      ++report.rows;
    }
    report.columns = checker.take();
    return report;
  }

  const auto s_cols = columns_for("s_"), ns_cols = columns_for("ns_");
  const auto obs_cols = observation_columns(csv, spec, "obs_", where_file);
  const auto wide = wide_columns(obs_cols);
  const auto action_cols = action_columns(csv, spec, where_file);
  const int reward_col = csv.col("reward"), term_col = csv.col("terminated");
  const int trunc_col = csv.col("truncated"), already_col = csv.col("already_terminated");
  if (reward_col < 0 || term_col < 0) throw std::runtime_error(where_file + " lacks reward/terminated");
  const bool trajectory = episode_col >= 0 && step_col >= 0;
  report.kind = trajectory ? "trajectory" : "setstate";

  std::string current_episode;
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    const auto& row = csv.rows[r];
    const auto where = static_cast<std::int64_t>(r) + 2;  // the line in the file
    const at::Tensor action = action_tensor(spec, row, action_cols, where_file + " row " + std::to_string(where));
    if (trajectory) {
      if (row[episode_col] != current_episode || number(row[step_col], "step") == 0) {
        current_episode = row[episode_col];
        if (seed_col >= 0) {
          env->reset(static_cast<std::uint64_t>(number(row[seed_col], "seed")));
        } else {  // recorded from a set first state: reset, then set_state as Gymnasium's
          env->reset(0);
          physical(*env).set_state(state_of(row, s_cols, where));
        }
      }
      // The state before the step: checks the reset distribution and the continuity of the trajectory.
      at::Tensor before = physical(*env).state();
      for (std::int64_t k = 0; k < N; ++k)
        checker.compare("s_" + spec.state_names[k], false, before[0][k].item<double>(),
                        number(row[s_cols[k]], "state"), where);
    } else {
      env->reset(0);
      at::Tensor s = state_of(row, s_cols, where);
      if (already_col >= 0 && row[already_col] == "1") {
        // Reach "already terminated" the way Gymnasium did: step once, then set the state again.
        physical(*env).set_state(s);
        env->step(action);
      }
      physical(*env).set_state(s);
    }
    StepResult res = env->step(action);
    at::Tensor after = physical(*env).state();
    for (std::int64_t k = 0; k < N; ++k)
      checker.compare("ns_" + spec.state_names[k], false, after[0][k].item<double>(), number(row[ns_cols[k]], "state"), where);
    compare_observation("obs_", obs_cols, wide, res, row, where);
    checker.compare("reward", false, res.reward.data_ptr<double>()[0], number(row[reward_col], "reward"), where);
    checker.flag("terminated", res.terminated.data_ptr<bool>()[0], row[term_col] == "1", where, report);
    if (trunc_col >= 0) checker.flag("truncated", res.truncated.data_ptr<bool>()[0], row[trunc_col] == "1", where, report);
    ++report.rows;
  }
  report.columns = checker.take();
  return report;
}

}  // namespace athletes
