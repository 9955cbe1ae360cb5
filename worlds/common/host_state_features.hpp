#pragma once
// StateEncoding's features of x, standardised, row by row on host memory: what the reward and
// continue heads see when they predict without a graph (planning's 32-row steps), without the
// ~15 small ATen operators of features() and Standardizer. The values alone; the LNN's inputs
// with their derivatives are host_lagrangian_inputs.hpp's.
#include <cmath>
#include <cstdint>
#include <vector>

#include "worlds/common/state_encoding.hpp"

namespace athletes {

/// out [B, stride] gets enc.size() features of each row of x [B, 2N] from column `column` on;
/// `mean`, `inv_std` [enc.size()] standardise them as Standardizer does (nullptr: none).
template <class T>
void host_state_features(const StateEncoding& enc, const T* mean, const T* inv_std, const T* x, std::int64_t B, T* out,
                         std::int64_t stride, std::int64_t column) {
  const std::int64_t N = enc.n, D = 2 * N, m = enc.base_size();
  std::vector<T> base(static_cast<std::size_t>(m));
  for (std::int64_t b = 0; b < B; ++b) {
    const T* xb = x + b * D;
    std::int64_t f = 0;
    for (const std::int64_t i : enc.angles) base[f++] = std::sin(xb[i]);
    for (const std::int64_t i : enc.angles) base[f++] = std::cos(xb[i]);
    if (enc.raw_angles)
      for (const std::int64_t i : enc.angles) {
        const T shifted = xb[i] + T(M_PI), period = T(2 * M_PI);  // ops::wrap_angle's remainder
        base[f++] = shifted - period * std::floor(shifted / period) - T(M_PI);
      }
    for (const std::int64_t i : enc.others) base[f++] = xb[i];
    for (std::int64_t j = 0; j < N; ++j) base[f++] = xb[N + j];
    T* row = out + b * stride + column;
    auto emit = [&](std::int64_t k, T value) { row[k] = inv_std ? value * inv_std[k] - mean[k] * inv_std[k] : value; };
    for (std::int64_t i = 0; i < m; ++i) emit(i, base[i]);
    if (enc.degree < 2) continue;
    std::int64_t k = m;
    for (std::int64_t i = 0; i < m; ++i)
      for (std::int64_t j = i; j < m; ++j) emit(k++, base[i] * base[j]);
  }
}

}  // namespace athletes
