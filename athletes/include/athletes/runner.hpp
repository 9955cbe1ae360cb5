#pragma once
// A runner drives an agent in an environment: collect, update, evaluate, report, checkpoint.
#include <atomic>
#include <memory>
#include <string>

#include "athletes/metrics.hpp"

namespace athletes {

class Agent;
class Environment;
class RunDirectory;
struct LoadedRun;
struct BuildContext;

struct RunContext {
  const LoadedRun& run;
  Environment& env;
  Agent& agent;
  RunDirectory* dir = nullptr;  // null: nothing is written (tests, evaluation)
  BuildContext& build;          // for evaluation environments
  const std::atomic<bool>* stop_requested = nullptr;  // set by SIGINT/SIGTERM
  bool resume = false;
};

struct RunOutcome {
  Metrics summary;  // env_steps, eval_return_mean, eval_return_std, wall_seconds, ...
  bool interrupted = false;
  bool non_finite = false;
};

class Runner {
 public:
  virtual ~Runner() = default;
  virtual RunOutcome run(RunContext& context) = 0;
};

}  // namespace athletes
