#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace athletes {

/// Runs drawn as one curve: the mean across them, with a ± std band.
struct CurveGroup {
  std::string label;
  std::vector<std::filesystem::path> runs;
};

struct PlotOptions {
  std::optional<double> threshold;  // a dashed horizontal line (a target return)
  std::optional<double> max_steps;  // the x axis ends here
};

/// Draws evaluation return over env steps from each run's metrics.csv with gnuplot, one curve
/// (mean ± std band across its runs) per group, into a .png or .svg. The training return is
/// drawn where no run has evaluations. Throws if a run has no metrics, or if gnuplot is missing
/// or fails.
void plot_learning_curves(const std::vector<CurveGroup>& groups, const std::filesystem::path& output,
                          const PlotOptions& options = {});

/// One group of runs (labelled by the output's name).
void plot_learning_curves(const std::vector<std::filesystem::path>& run_dirs, const std::filesystem::path& output);

/// Lines from a CSV file whose first column is x and whose other columns (named in the header)
/// are one curve each; `log_y` for errors spanning decades.
void plot_csv_columns(const std::filesystem::path& csv, const std::filesystem::path& output, const std::string& title,
                      const std::string& xlabel, const std::string& ylabel, bool log_y);

}  // namespace athletes
