#pragma once
// What networks see of a generalised state x = (q, q̇): sin q and cos q of angular coordinates
// (and, optionally, the wrapped angle itself: without a raw coordinate a term like u·q cannot be
// represented, ∂L/∂q of a periodic function never being constant), the other coordinates and
// all velocities as they are, and optionally their degree-2 products. The same code runs on
// tensors and on jets.
#include <cstdint>
#include <vector>

#include "athletes/environment.hpp"
#include "athletes/numerics/jet.hpp"

namespace athletes {

struct StateEncoding {
  std::int64_t n = 0;  // number of coordinates N
  std::vector<std::int64_t> angles, others;
  std::vector<std::int64_t> invariant;  // coordinates left out (Coordinates::is_invariant, when dropped); their velocities stay
  bool raw_angles = false;
  std::int64_t degree = 1;  // 1: base features; 2: plus their pairwise products

  StateEncoding() = default;
  /// `drop_invariant`: the coordinates the task is invariant to shifting are not features.
  StateEncoding(const Coordinates& c, bool raw_angles_, std::int64_t degree_, bool drop_invariant = false)
      : raw_angles(raw_angles_), degree(degree_) {
    n = static_cast<std::int64_t>(c.size());
    for (std::int64_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (drop_invariant && c.invariant(k)) invariant.push_back(i);
      else (c.is_angle[k] ? angles : others).push_back(i);
    }
  }

  std::int64_t base_size() const {
    return static_cast<std::int64_t>(angles.size()) * (raw_angles ? 3 : 2) + static_cast<std::int64_t>(others.size()) + n;
  }
  std::int64_t size() const {
    const auto b = base_size();
    return degree >= 2 ? b + b * (b + 1) / 2 : b;
  }

  template <class V>
  V base(const V& x) const {
    std::vector<V> parts;
    if (!angles.empty()) {
      V a = ops::columns(x, angles);
      parts.push_back(ops::sin(a));
      parts.push_back(ops::cos(a));
      if (raw_angles) parts.push_back(ops::wrap_angle(a));
    }
    if (!others.empty()) parts.push_back(ops::columns(x, others));
    std::vector<std::int64_t> velocities;
    for (std::int64_t i = 0; i < n; ++i) velocities.push_back(n + i);
    parts.push_back(ops::columns(x, velocities));
    return ops::cat(parts);
  }

  template <class V>
  V features(const V& x) const {
    V b = base(x);
    if (degree < 2) return b;
    std::vector<std::int64_t> left, right;
    const auto m = base_size();
    for (std::int64_t i = 0; i < m; ++i)
      for (std::int64_t j = i; j < m; ++j) {
        left.push_back(i);
        right.push_back(j);
      }
    return ops::cat({b, ops::mul(ops::columns(b, left), ops::columns(b, right))});
  }

  /// Which features are bounded whatever the state (sin q, cos q, the wrapped angle and their
  /// products), [size()]. These are not standardised by the data's spread: fitted to states near
  /// upright, where cos θ varies by 0.005, standardisation multiplied it by 200, and every state
  /// an open-loop rollout reached beyond the data became a feature hundreds of deviations out.
  std::vector<bool> bounded_features() const {
    std::vector<bool> b;
    for (int k = 0; k < (raw_angles ? 3 : 2); ++k)
      for (std::size_t i = 0; i < angles.size(); ++i) b.push_back(true);
    if (angles.empty()) b.clear();
    b.resize(static_cast<std::size_t>(base_size()), false);  // other coordinates, velocities
    if (degree < 2) return b;
    const auto m = static_cast<std::size_t>(base_size());
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = i; j < m; ++j) b.push_back(b[i] && b[j]);
    return b;
  }

  /// Which entries of x are angles (their differences are wrapped), [2N]: those of `c`, also the
  /// ones left out of the features.
  static std::vector<bool> angle_mask(const Coordinates& c) {
    std::vector<bool> m(2 * c.size(), false);
    for (std::size_t i = 0; i < c.size(); ++i) m[i] = c.is_angle[i];
    return m;
  }
};

}  // namespace athletes
