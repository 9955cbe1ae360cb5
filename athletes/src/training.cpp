#include "athletes/training.hpp"

#include <ATen/ATen.h>

#include <fstream>
#include <sstream>

#include "athletes/agent.hpp"
#include "athletes/numerics/blas.hpp"
#include "athletes/csv.hpp"
#include "athletes/environment.hpp"
#include "athletes/log.hpp"

namespace athletes {

Session::Session(const LoadedRun& run) : run_(run) {
  apply_thread_count(run.config.threads);
  logger()->debug("{}", select_blas_kernels());
  at::manual_seed(run.config.seed);
  context_.device = c10::Device(run.config.device);
  context_.seed = run.config.seed;
  context_.logger = logger();
  BuildContext env_ctx = context_.child("env");
  env_ = run.config.env.build(env_ctx);
  context_.env = std::make_shared<EnvironmentSpec>(env_->spec());
  context_.physics = physics_of(*env_);
  BuildContext agent_ctx = context_.child("agent");
  agent_ = run.config.agent.build(agent_ctx);
  BuildContext runner_ctx = context_.child("runner");
  runner_ = run.config.runner.build(runner_ctx);
}

Session::~Session() = default;

RunOutcome Session::run(RunDirectory* dir, const std::atomic<bool>* stop_requested, bool resume) {
  RunContext ctx{run_, *env_, *agent_, dir, context_, stop_requested, resume};
  return runner_->run(ctx);
}

void write_seed_aggregate(const std::filesystem::path& base, const std::vector<std::filesystem::path>& runs) {
  // env_steps -> eval returns of each seed (report rows that carry an evaluation).
  std::map<double, std::vector<double>> by_step;
  for (const auto& r : runs) {
    std::ifstream in(r / "metrics.csv");
    std::string header, line;
    if (!std::getline(in, header)) continue;
    auto cols = split_csv_line(header);
    auto find = [&](const std::string& c) { return std::find(cols.begin(), cols.end(), c) - cols.begin(); };
    const auto step_col = static_cast<std::size_t>(find("env_steps"));
    const auto eval_col = static_cast<std::size_t>(find("eval_return_mean"));
    while (std::getline(in, line)) {
      auto cells = split_csv_line(line);
      if (step_col >= cells.size() || eval_col >= cells.size() || cells[eval_col].empty()) continue;
      by_step[std::stod(cells[step_col])].push_back(std::stod(cells[eval_col]));
    }
  }
  std::ofstream out(base / "aggregate.csv");
  out << "env_steps,seeds,eval_return_mean,eval_return_std\n";
  for (const auto& [step, values] : by_step) {
    double mean = 0, var = 0;
    for (double v : values) mean += v;
    mean /= static_cast<double>(values.size());
    for (double v : values) var += (v - mean) * (v - mean);
    var /= static_cast<double>(values.size());
    out << step << "," << values.size() << "," << mean << "," << std::sqrt(var) << "\n";
  }
}

}  // namespace athletes
