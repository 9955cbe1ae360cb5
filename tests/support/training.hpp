#pragma once
// Driving a session's agent by hand, as the runner does: a collector steps the environment and
// the agent updates on every full rollout.
#include <vector>

#include "athletes/agent.hpp"
#include "athletes/collector.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"

namespace athletes::testing {

/// The runner's rollout length in the resolved config (OffPolicy's train_freq).
inline std::int64_t rollout_steps(const LoadedRun& run) {
  const config::Node node = run.config.runner.to_node();
  const config::Node* steps = node.find("rollout_steps");
  return std::stoll((steps ? steps : node.find("train_freq"))->text());  // OnPolicy's or OffPolicy's
}

/// Steps the session's agent in its environment (reset with `seed`) until it has updated
/// `updates` times; returns the metrics of every update. `actions`, if given, receives every
/// action the environment was given; `context` is what every update is told.
inline std::vector<Metrics> train_updates(Session& s, const LoadedRun& run, int updates, std::uint64_t seed = 0,
                                          std::vector<at::Tensor>* actions = nullptr, UpdateContext context = {}) {
  std::vector<Metrics> all;
  Collector collector(s.env(), rollout_steps(run), s.context().device);
  collector.start(s.env().reset(seed), s.agent());
  while (static_cast<int>(all.size()) < updates) {
    if (collector.rollout().full()) {
      all.push_back(s.agent().update(collector.rollout(), context));
      collector.rollout().clear();
      if (static_cast<int>(all.size()) == updates) break;
    }
    if (actions) actions->push_back(collector.rollout().pending_applied_action.clone());
    collector.step(s.agent());
  }
  return all;
}

}  // namespace athletes::testing
