#pragma once
// The comma-separated files Athletes reads back: metrics.csv, golden transitions.
#include <string>
#include <vector>

namespace athletes {

/// Splits one line at commas (no quoting: these files hold numbers and names).
std::vector<std::string> split_csv_line(const std::string& line);

}  // namespace athletes
