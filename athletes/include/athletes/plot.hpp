#pragma once
#include <filesystem>
#include <vector>

namespace athletes {

/// Draws evaluation return (mean ± std band across the runs) over env steps from each run's
/// metrics.csv with gnuplot, into a .png or .svg. Throws if gnuplot is missing or fails.
void plot_learning_curves(const std::vector<std::filesystem::path>& run_dirs, const std::filesystem::path& output);

}  // namespace athletes
