#include "athletes/tools/plot.hpp"

#include "athletes/csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace athletes {
namespace {

struct Series {
  std::map<double, std::vector<double>> eval, train;  // env_steps -> values across runs
};

Series read_returns(const std::vector<std::filesystem::path>& runs) {
  Series s;
  for (const auto& r : runs) {
    std::ifstream in(r / "metrics.csv");
    std::string header, line;
    if (!std::getline(in, header)) throw std::runtime_error("no metrics.csv in " + r.string());
    auto cols = split_csv_line(header);
    auto index = [&](const std::string& c) {
      for (std::size_t i = 0; i < cols.size(); ++i)
        if (cols[i] == c) return static_cast<int>(i);
      return -1;
    };
    const int step_col = index("env_steps"), e = index("eval_return_mean"), t = index("return_mean");
    while (std::getline(in, line)) {
      auto cells = split_csv_line(line);
      auto value = [&](int i) { return i >= 0 && i < static_cast<int>(cells.size()) && !cells[i].empty() ? std::stod(cells[i]) : NAN; };
      const double step = value(step_col);
      if (std::isfinite(value(e))) s.eval[step].push_back(value(e));
      if (std::isfinite(value(t))) s.train[step].push_back(value(t));
    }
  }
  return s;
}

// gnuplot's string literal: single quotes doubled.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string terminal_for(const std::filesystem::path& output) {
  if (output.extension() == ".svg") return "set terminal svg size 900,540 dynamic\n";
  if (output.extension() == ".png") return "set terminal pngcairo size 900,540\n";
  throw std::invalid_argument("plot output must end in .png or .svg: " + output.string());
}

void run_gnuplot(const std::filesystem::path& script) {
  const std::string cmd = "gnuplot " + quoted(script.string()) + " 2>&1";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("gnuplot failed on " + script.string() + " (is gnuplot installed?)");
}

}  // namespace

void plot_learning_curves(const std::vector<CurveGroup>& groups, const std::filesystem::path& output,
                          const PlotOptions& options) {
  if (groups.empty()) throw std::invalid_argument("nothing to plot");
  std::vector<Series> series;
  bool any_eval = false;
  for (const auto& g : groups) {
    series.push_back(read_returns(g.runs));
    any_eval = any_eval || !series.back().eval.empty();
  }
  const std::string terminal = terminal_for(output);
  const auto stem = output.parent_path() / output.stem();
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  std::ostringstream plots;
  double first_step = INFINITY, last_step = -INFINITY, lowest = INFINITY, highest = -INFINITY;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const auto& points = any_eval ? series[i].eval : series[i].train;
    if (points.empty()) throw std::runtime_error("no returns to plot for " + groups[i].label);
    for (const auto& [step, v] : points) first_step = std::min<double>(first_step, step), last_step = std::max<double>(last_step, step);
    const auto data = stem.string() + "." + std::to_string(i) + ".dat";
    std::ofstream out(data);
    for (const auto& [step, v] : points) {
      double m = 0, var = 0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      for (double x : v) var += (x - m) * (x - m);
      const double sd = std::sqrt(var / static_cast<double>(v.size()));
      out << step << " " << m << " " << m - sd << " " << m + sd << "\n";
      lowest = std::min(lowest, m - sd), highest = std::max(highest, m + sd);
    }
    const std::string colour = colours[i % 8];
    const std::size_t n = groups[i].runs.size();
    plots << (i ? ", " : "") << quoted(data) << " using 1:3:4 with filledcurves fs transparent solid 0.2 lc rgb '" << colour
          << "' notitle, " << quoted(data) << " using 1:2 with lines lw 2 lc rgb '" << colour << "' title "
          << quoted(groups[i].label + " (" + std::to_string(n) + " run" + (n == 1 ? "" : "s") + ", mean ± std)");
  }
  if (options.threshold)
    plots << ", " << *options.threshold << " with lines dt 2 lc rgb '#555555' title 'target " << *options.threshold << "'";
  const auto script = stem.string() + ".gp";
  {
    std::ofstream gp(script);
    gp << terminal << "set output " << quoted(output.string()) << "\n";
    gp << "set xlabel 'real environment steps'\nset ylabel '" << (any_eval ? "evaluation" : "training") << " return'\n";
    if (options.max_steps) gp << "set xrange [0:" << *options.max_steps << "]\n";
    else if (first_step == last_step) gp << "set xrange [0:" << 2 * last_step + 1 << "]\n";  // one point: no empty ranges
    if (lowest == highest && !options.threshold) gp << "set yrange [" << lowest - 1 << ":" << highest + 1 << "]\n";
    // Labels as written: run and config names hold underscores, which enhanced text would subscript.
    gp << "set grid\nset key bottom right noenhanced\nplot " << plots.str() << "\n";
  }
  run_gnuplot(script);
}

void plot_learning_curves(const std::vector<std::filesystem::path>& run_dirs, const std::filesystem::path& output) {
  plot_learning_curves({CurveGroup{output.stem().string(), run_dirs}}, output);
}

void plot_csv_columns(const std::filesystem::path& csv, const std::filesystem::path& output, const std::string& title,
                      const std::string& xlabel, const std::string& ylabel, bool log_y) {
  std::ifstream in(csv);
  std::string header;
  if (!std::getline(in, header)) throw std::runtime_error("empty CSV " + csv.string());
  const std::size_t columns = split_csv_line(header).size();
  if (columns < 2) throw std::runtime_error(csv.string() + ": no curves (one column)");
  const std::string terminal = terminal_for(output);
  const auto script = (output.parent_path() / output.stem()).string() + ".gp";
  {
    std::ofstream gp(script);
    gp << terminal << "set output " << quoted(output.string()) << "\n";
    gp << "set datafile separator ','\nset title " << quoted(title) << " noenhanced\n";
    gp << "set xlabel " << quoted(xlabel) << "\nset ylabel " << quoted(ylabel) << "\nset grid\nset key top left noenhanced\n";
    if (log_y) gp << "set logscale y\n";
    gp << "plot for [i=2:" << columns << "] " << quoted(csv.string()) << " using 1:i with lines lw 2 title columnhead(i)\n";
  }
  run_gnuplot(script);
}

}  // namespace athletes
