#include "athletes/plot.hpp"

#include "athletes/csv.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace athletes {
void plot_learning_curves(const std::vector<std::filesystem::path>& runs, const std::filesystem::path& output) {
  // env_steps -> values across runs; the training return is drawn where no evaluation exists.
  std::map<double, std::vector<double>> eval, train;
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
    const int s = index("env_steps"), e = index("eval_return_mean"), t = index("return_mean");
    while (std::getline(in, line)) {
      auto cells = split_csv_line(line);
      auto value = [&](int i) { return i >= 0 && i < static_cast<int>(cells.size()) && !cells[i].empty() ? std::stod(cells[i]) : NAN; };
      const double step = value(s);
      if (std::isfinite(value(e))) eval[step].push_back(value(e));
      if (std::isfinite(value(t))) train[step].push_back(value(t));
    }
  }
  const auto& series = eval.empty() ? train : eval;
  if (series.empty()) throw std::runtime_error("no returns to plot");
  const auto data = output.parent_path() / (output.stem().string() + ".dat");
  {
    std::ofstream out(data);
    for (const auto& [step, v] : series) {
      double m = 0, var = 0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      for (double x : v) var += (x - m) * (x - m);
      const double sd = std::sqrt(var / static_cast<double>(v.size()));
      out << step << " " << m << " " << m - sd << " " << m + sd << "\n";
    }
  }
  const bool svg = output.extension() == ".svg";
  const auto script = output.parent_path() / (output.stem().string() + ".gp");
  {
    std::ofstream gp(script);
    gp << (svg ? "set terminal svg size 900,540\n" : "set terminal pngcairo size 900,540\n");
    gp << "set output '" << output.string() << "'\n";
    gp << "set xlabel 'environment steps'\nset ylabel '" << (eval.empty() ? "training" : "evaluation") << " return'\n";
    gp << "set grid\nset key bottom right\n";
    gp << "plot '" << data.string() << "' using 1:3:4 with filledcurves fs transparent solid 0.25 lc rgb '#1f77b4' title '± std (" << runs.size()
       << " run" << (runs.size() == 1 ? "" : "s") << ")', '' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'mean'\n";
  }
  const std::string cmd = "gnuplot '" + script.string() + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("gnuplot failed (is gnuplot installed?)");
}

}  // namespace athletes
