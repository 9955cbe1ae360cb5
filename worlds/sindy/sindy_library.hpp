#pragma once
// SINDy's candidate functions Θ(x, u): every monomial up to a degree of the library's variables --
// sin and cos of each angle coordinate (or the wrapped angle itself), the other coordinates, the
// velocities and the physical inputs -- and a constant. Named, so that a fitted model prints as
// equations ("theta_dot' - theta_dot = 0.75 sin(theta) + 0.15 u0").
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

#include "athletes/environment.hpp"

namespace athletes {

class SindyLibrary {
 public:
  SindyLibrary() = default;
  SindyLibrary(const Coordinates& coordinates, std::int64_t inputs, std::int64_t degree, bool trigonometric);

  /// x [B, 2N], u [B, U] -> Θ [B, size()] (differentiable; x's dtype).
  at::Tensor operator()(const at::Tensor& x, const at::Tensor& u) const;
  std::int64_t size() const { return static_cast<std::int64_t>(names_.size()); }
  /// The candidate functions' names, column by column ("1", "sin(theta)", "theta_dot^2", "x u0").
  const std::vector<std::string>& names() const { return names_; }
  /// The state's names (q, then "<q>_dot"): the left-hand sides of the equations.
  const std::vector<std::string>& state_names() const { return state_names_; }

 private:
  at::Tensor variables(const at::Tensor& x, const at::Tensor& u) const;  // [B, V]

  Coordinates coordinates_;
  std::int64_t inputs_ = 0, degree_ = 1;
  bool trigonometric_ = true;
  // monomials_[d - 2]: for degree d >= 2, d index columns into the variables, one row per monomial.
  std::vector<at::Tensor> monomials_;
  std::vector<std::string> names_, state_names_;
};

}  // namespace athletes
