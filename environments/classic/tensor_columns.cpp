#include "environments/classic/tensor_columns.hpp"

#include <ATen/ATen.h>

#include "environments/classic/scalar_math.hpp"

namespace athletes::classic {

at::Tensor clip(const at::Tensor& x, double lo, double hi) { return at::clamp(at::clamp_min(x, lo), c10::nullopt, hi); }

at::Tensor py_square(const at::Tensor& x) { return x * x; }
at::Tensor either(const at::Tensor& a, const at::Tensor& b) { return a.logical_or(b); }

at::Tensor column(const at::Tensor& x, int64_t i) { return x.select(1, i); }

at::Tensor stack_columns(const std::vector<at::Tensor>& columns) { return at::stack(columns, 1); }

at::Tensor wrap_angle(const at::Tensor& x) {
  const double two_pi = 2 * M_PI;
  auto up = at::clamp_min(at::ceil((x.detach() - M_PI) / two_pi), 0);
  auto down = at::clamp_min(at::ceil((-M_PI - x.detach()) / two_pi), 0);
  return x - two_pi * up + two_pi * down;
}

}  // namespace athletes::classic
