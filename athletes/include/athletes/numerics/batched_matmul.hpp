#pragma once
// Batched matrix products for the many small matrices of jets and Lagrangian terms. libtorch
// 1.13's CPU bmm (and matmul with a batch) multiplies a batch of matrices one `mm` call per
// sample once a product has ≥ 400 multiply-adds — for B = 256 samples of [3, 256] × [256, 3] that
// is 256 dispatches, selects and BLAS calls, and its backward two more such loops (the Acrobot
// LNNc fitting step made 609k operator calls in 5 steps, 117k without them; its CPU time changed
// by less than the noise, measured: bench/world_model_step). Here a 2-D operand is folded into
// one large product, and a batch of products whose outer sizes are small is computed as an
// elementwise product summed over the inner index, one pass for the whole batch. Same values up
// to the order of the summation; autograd differentiates through either path.
#include <ATen/core/Tensor.h>

namespace athletes {

/// a [..., M, K] @ b [..., K, N] with matmul's broadcasting of the batch dimensions.
at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b);

}  // namespace athletes
