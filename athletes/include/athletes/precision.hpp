#pragma once
#include "athletes/config/types.hpp"

namespace athletes {
/// The floating-point precision a component computes in.
ATHLETES_ENUM(Precision, float32, float64)
}  // namespace athletes
