#pragma once
// Small helpers for writing the physics on [B, D] tensors column by column.
#include <ATen/core/Tensor.h>

#include <vector>

namespace athletes::classic {

at::Tensor column(const at::Tensor& x, int64_t i);
at::Tensor stack_columns(const std::vector<at::Tensor>& columns);
/// Discrete int64 [B] -> forces[a]; one-hot or relaxed [B, n] -> a · forces; always [B, 1] float64
/// (or the relaxed action's dtype, so gradients flow).
at::Tensor discrete_physical_input(const at::Tensor& action, const std::vector<double>& forces);
/// Box actions [B] or [B, 1] -> [B, 1].
at::Tensor box_physical_input(const at::Tensor& action);
/// Wraps angles into [-π, π] like Gymnasium's loop (one period at a time); gradient 1.
at::Tensor wrap_angle(const at::Tensor& x);

}  // namespace athletes::classic
