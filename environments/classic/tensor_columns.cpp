#include "environments/classic/tensor_columns.hpp"

#include <ATen/ATen.h>

#include "environments/classic/scalar_math.hpp"

namespace athletes::classic {

at::Tensor clip(const at::Tensor& x, double lo, double hi) { return at::clamp(at::clamp_min(x, lo), c10::nullopt, hi); }

at::Tensor py_square(const at::Tensor& x) { return x * x; }

at::Tensor column(const at::Tensor& x, int64_t i) { return x.select(1, i); }

at::Tensor stack_columns(const std::vector<at::Tensor>& columns) { return at::stack(columns, 1); }

at::Tensor discrete_physical_input(const at::Tensor& action, const std::vector<double>& forces) {
  auto f = at::tensor(forces, at::TensorOptions().dtype(at::kDouble).device(action.device()));
  if (!at::isFloatingType(action.scalar_type())) return f.index_select(0, action.reshape({-1}).to(at::kLong)).unsqueeze(1);
  if (action.dim() != 2 || action.size(1) != static_cast<int64_t>(forces.size()))
    throw std::invalid_argument("a relaxed discrete action must be [B, " + std::to_string(forces.size()) + "]");
  return action.matmul(f.to(action.scalar_type())).unsqueeze(1);
}

at::Tensor box_physical_input(const at::Tensor& action) {
  at::Tensor a = at::isFloatingType(action.scalar_type()) ? action : action.to(at::kDouble);
  return a.dim() == 1 ? a.unsqueeze(1) : a;
}

at::Tensor wrap_angle(const at::Tensor& x) {
  const double two_pi = 2 * M_PI;
  auto up = at::clamp_min(at::ceil((x.detach() - M_PI) / two_pi), 0);
  auto down = at::clamp_min(at::ceil((-M_PI - x.detach()) / two_pi), 0);
  return x - two_pi * up + two_pi * down;
}

}  // namespace athletes::classic
