#pragma once
// Small helpers for writing the physics on [B, D] tensors column by column.
#include <ATen/core/Tensor.h>

#include <vector>

namespace athletes::classic {

at::Tensor column(const at::Tensor& x, int64_t i);
at::Tensor stack_columns(const std::vector<at::Tensor>& columns);
/// Wraps angles into [-π, π] like Gymnasium's loop (one period at a time); gradient 1.
at::Tensor wrap_angle(const at::Tensor& x);

}  // namespace athletes::classic
