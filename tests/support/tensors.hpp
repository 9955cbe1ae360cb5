#pragma once
#include <ATen/ATen.h>

#include <initializer_list>
#include <vector>

namespace athletes::testing {

/// A float64 [rows, cols] tensor from nested braces: matrix({{1, 2}, {3, 4}}).
inline at::Tensor matrix(std::initializer_list<std::initializer_list<double>> rows) {
  std::vector<double> flat;
  std::int64_t cols = 0;
  for (const auto& r : rows) {
    cols = static_cast<std::int64_t>(r.size());
    flat.insert(flat.end(), r.begin(), r.end());
  }
  return at::tensor(flat, at::kDouble).reshape({static_cast<std::int64_t>(rows.size()), cols});
}

}  // namespace athletes::testing
