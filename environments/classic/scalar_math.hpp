#pragma once
// Helpers the physics templates call unqualified, for double and for at::Tensor, so one
// definition of each environment's equations serves the real step and the differentiable model.
#include <algorithm>
#include <cmath>

namespace at {
class Tensor;
}

namespace athletes::classic {

using std::cos;
using std::sin;

/// np.clip / min(max(x, lo), hi): lo wins over hi, exactly as Gymnasium writes it.
inline double clip(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
at::Tensor clip(const at::Tensor& x, double lo, double hi);

}  // namespace athletes::classic
