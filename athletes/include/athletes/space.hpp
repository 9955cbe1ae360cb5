#pragma once
#include <c10/core/ScalarType.h>

#include <cstdint>
#include <string>
#include <vector>

namespace athletes {

/// The set of valid observations or actions of one sub-environment (Gymnasium's Box and Discrete).
struct Space {
  enum class Kind { Box, Discrete };
  Kind kind = Kind::Box;
  std::vector<std::int64_t> shape;  // of one sub-environment's value
  std::vector<double> low, high;    // Box bounds, flattened (may be +-inf)
  c10::ScalarType dtype = c10::ScalarType::Float;
  std::int64_t n = 0;               // Discrete: values 0..n-1

  static Space box(std::vector<double> low, std::vector<double> high,
                   c10::ScalarType dtype = c10::ScalarType::Float);
  static Space discrete(std::int64_t n);

  bool is_discrete() const { return kind == Kind::Discrete; }
  /// Number of scalars per sub-environment (1 for Discrete).
  std::int64_t flat_size() const;
  std::string str() const;  // "Box(3, float32)", "Discrete(2)"
};

}  // namespace athletes
