#pragma once
// A box of generalised states: where a world model has seen data. Dyna's `data_bounds_margin`
// truncates imagined episodes leaving its replay data's, widened; `athletes world eval` counts
// the imagined episodes that leave the acting policy's.
#include <ATen/core/Tensor.h>

namespace athletes {

struct StateRange {
  at::Tensor low, high;  // [2N] float64 on the host
};

/// The range of `states` [R, 2N] per entry, widened on each side by `margin` × its extent (an
/// extent of 0 still leaves a band of margin × 1e-3).
StateRange widened_range(const at::Tensor& states, double margin);

/// Per row of `x` [R, 2N], the entry furthest outside [low, high] in extents of its range (the
/// entry a state left the range through; for a row inside, the one nearest an end) [R] int64.
at::Tensor furthest_outside(const at::Tensor& x, const at::Tensor& low, const at::Tensor& high);

}  // namespace athletes
