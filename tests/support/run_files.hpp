#pragma once
// Reading what a run directory holds, for comparisons in tests.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/helpers.hpp"

namespace athletes::testing {

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A number of the run's summary.json (`"key": value`); NaN when it has none.
inline double summary_number(const std::filesystem::path& dir, const std::string& key) {
  const std::string summary = read(dir / "summary.json");
  const auto at = summary.find("\"" + key + "\": ");
  return at == std::string::npos ? std::nan("") : std::stod(summary.substr(at + key.size() + 4));
}

/// metrics.csv without the timing columns (sps, time.*), for exact comparison.
inline std::vector<std::string> metrics_without_timing(const std::filesystem::path& dir) {
  std::ifstream in(dir / "metrics.csv");
  std::string line;
  std::vector<std::string> rows;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string c, kept;
    for (std::size_t i = 0; std::getline(ss, c, ','); ++i)
      if (i < cols.size() && cols[i] != "sps" && cols[i].find("time.") == std::string::npos) kept += c + ",";
    rows.push_back(kept);
  }
  return rows;
}

/// The reports of `config` trained for `total` steps in one go (`whole`) and of the same run cut
/// at `cut` steps and resumed for the rest (`resumed`), both without timing columns, with the
/// command lines' output for a failure's message.
struct ResumeComparison {
  std::vector<std::string> whole, resumed;
  std::string output;
  std::filesystem::path whole_dir;
};
inline ResumeComparison compare_resumed(const std::filesystem::path& base, const std::string& config, const std::string& args,
                                        long total, long cut) {
  ResumeComparison c;
  c.whole_dir = base / "whole";
  const std::string train = cli() + " train " + config + " " + args;
  const CommandResult whole = run_command(train + " runner.total_steps=" + std::to_string(total) + " --run-dir " + c.whole_dir.string());
  const CommandResult first = run_command(train + " runner.total_steps=" + std::to_string(cut) + " --run-dir " + (base / "cut").string());
  const CommandResult resumed =
      run_command(cli() + " train --resume " + (base / "cut").string() + " runner.total_steps=" + std::to_string(total));
  c.output = whole.output + first.output + resumed.output;
  if (whole.exit_code != 0 || first.exit_code != 0 || resumed.exit_code != 0) return c;  // empty rows: a failure
  c.whole = metrics_without_timing(c.whole_dir);
  c.resumed = metrics_without_timing(base / "cut");
  return c;
}

}  // namespace athletes::testing
