#pragma once
// A training session: the components of a run config built and wired together.
#include <atomic>
#include <filesystem>
#include <memory>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/run_config.hpp"
#include "athletes/runner.hpp"

namespace athletes {

class Session {
 public:
  /// Applies threads and seeds, then builds the environment, the agent (which sees the
  /// environment's spaces) and the runner. Throws if a component rejects its config.
  explicit Session(const LoadedRun& run);
  ~Session();

  Environment& env() { return *env_; }
  Agent& agent() { return *agent_; }
  BuildContext& context() { return context_; }
  RunOutcome run(RunDirectory* dir, const std::atomic<bool>* stop_requested, bool resume);

 private:
  const LoadedRun& run_;
  BuildContext context_;
  std::unique_ptr<Environment> env_;
  std::unique_ptr<Agent> agent_;
  std::unique_ptr<Runner> runner_;
};

/// After `train --seeds`: `aggregate.csv` (mean and std across seeds per env_steps) in `base`.
void write_seed_aggregate(const std::filesystem::path& base, const std::vector<std::filesystem::path>& runs);

}  // namespace athletes
