#pragma once
#include <map>
#include <string>

namespace athletes {

/// Name -> value, e.g. "actor_loss". A parent prefixes its children's metrics with their path.
using Metrics = std::map<std::string, double>;

inline void merge_metrics(Metrics& into, const Metrics& from, const std::string& prefix) {
  for (const auto& [k, v] : from) into[prefix.empty() ? k : prefix + "." + k] = v;
}

}  // namespace athletes
