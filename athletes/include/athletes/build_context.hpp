#pragma once
// What a parent hands to the children it builds: where tensors live, a seed, a logger, the spaces
// of the environment the component serves, and the component's nesting path (for metric names).
#include <c10/core/Device.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace spdlog {
class logger;
}

namespace athletes {

struct EnvironmentSpec;
class Physics;

struct BuildContext {
  c10::Device device{c10::DeviceType::CPU};
  std::uint64_t seed = 0;
  std::shared_ptr<spdlog::logger> logger;
  std::shared_ptr<const EnvironmentSpec> env;  // null while building the environment itself
  std::shared_ptr<const Physics> physics;      // the environment's differentiable dynamics, if any
  std::string path;                            // "agent.model_free_agent"

  /// The context for a child named `name`: path extended, seed derived from the path so that
  /// adding a sibling does not change the other children's seeds.
  BuildContext child(std::string_view name) const;
  /// `path.name`, or `name` at the top.
  std::string child_path(std::string_view name) const;
};

/// SplitMix64-style mixing of a seed with a label.
std::uint64_t derive_seed(std::uint64_t seed, std::string_view label);

}  // namespace athletes
