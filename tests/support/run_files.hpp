#pragma once
// Reading what a run directory holds, for comparisons in tests.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace athletes::testing {

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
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

}  // namespace athletes::testing
