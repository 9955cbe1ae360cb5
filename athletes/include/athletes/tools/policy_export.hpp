#pragma once
// A trained policy (athletes/dense_policy.hpp) as a self-contained C++17 header (`athletes
// export`): constexpr float weights, the forward pass, no dependency beyond the standard library,
// no heap allocation, no exceptions.
#include <string>

#include "athletes/dense_policy.hpp"

namespace athletes {

/// The header: namespace `name` with kObservationSize, kActionSize, kDiscrete, kEnvironment and
/// `act(const float* observation, float* action)` (Box) or `int act(const float* observation)`.
std::string policy_header(const DensePolicy& policy, const std::string& name, const std::string& source);
/// How to call it, for the README beside the header.
std::string policy_readme(const DensePolicy& policy, const std::string& name, const std::string& source);

}  // namespace athletes
