#include "athletes/state_range.hpp"

#include <ATen/ATen.h>

namespace athletes {

StateRange widened_range(const at::Tensor& states, double margin) {
  const at::Tensor x = states.detach().to(at::kCPU, at::kDouble);
  const at::Tensor lo = std::get<0>(x.min(0)), hi = std::get<0>(x.max(0));
  const at::Tensor width = (hi - lo).clamp_min(1e-3) * margin;
  return {lo - width, hi + width};
}

at::Tensor furthest_outside(const at::Tensor& x, const at::Tensor& low, const at::Tensor& high) {
  const at::Tensor beyond = at::maximum(low - x, x - high) / (high - low).clamp_min(1e-12);
  return beyond.nan_to_num(-1.0).argmax(1);
}

}  // namespace athletes
