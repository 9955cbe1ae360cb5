#pragma once
#include <ATen/ATen.h>

#include "athletes/numerics/jet.hpp"

namespace athletes::testing {

/// A jet of x that is not the identity: x(z) = z + 0.3 (z ⊙ z) C for a random constant C, so the
/// chain rule's Hessian terms are exercised too.
inline Jet curved_jet(const at::Tensor& z) {
  const std::int64_t B = z.size(0), D = z.size(1);
  const at::Tensor C = at::randn({D, D}, z.options());
  Jet y;
  y.value = z + 0.3 * at::mm(z * z, C);
  y.jacobian = at::eye(D, z.options()).expand({B, D, D}) + 0.6 * (z.unsqueeze(2) * C).transpose(1, 2);  // ∂y_i/∂z_j
  at::Tensor h = at::zeros({B, D, D, D}, z.options());
  for (std::int64_t i = 0; i < D; ++i)
    for (std::int64_t j = 0; j < D; ++j) h.select(1, i).select(1, j).select(1, j).fill_(0.6 * C[j][i].item<double>());
  y.hessian = h;
  return y;
}

}  // namespace athletes::testing
