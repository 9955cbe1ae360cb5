#pragma once
// Sequentially thresholded least squares (Brunton, Proctor & Kutz 2016; pysindy's STLSQ): the
// ridge solution of Y ≈ Θ Ξ, its entries below the threshold in magnitude set to zero and the
// rest refitted on their own, until the set of terms stops changing. Works on the normal
// equations, so a bootstrap resample is a weighting of the same rows.
#include <ATen/core/Tensor.h>

#include <cstdint>

namespace athletes {

struct StlsqOptions {
  double threshold = 7e-3;  // λ: |ξ| below it is no term
  double ridge = 5e-5;      // α: ||Y − ΘΞ||² + α ||Ξ||²
  std::int64_t max_iterations = 20;
};

/// gram = Θᵀ W Θ [F, F], moments = Θᵀ W Y [F, T] (W: row weights) -> Ξ [F, T], float64.
at::Tensor stlsq(const at::Tensor& gram, const at::Tensor& moments, const StlsqOptions& options);

}  // namespace athletes
