#pragma once
// How many rows an update step takes: `all` or a positive number (PPO's minibatches, Dreaming's
// start states).
#include <cstdint>
#include <string>

#include "athletes/config/node.hpp"

namespace athletes {

/// `all` or a positive number of samples.
struct BatchSize {
  std::int64_t value = 0;  // 0: the whole batch
  static BatchSize from_node(const config::Node& n, const std::string& path);
  config::Node to_node() const;
  static std::string type_description() { return "`all` or a positive integer"; }
};

}  // namespace athletes
