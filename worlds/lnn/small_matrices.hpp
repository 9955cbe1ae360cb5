#pragma once
// Dense linear algebra on one small matrix (N ≤ 6, row-major) for the per-row work of the host
// kernels (host_lagrangian_fit.cpp): a solve, a definiteness check, the least eigenpair.
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace athletes::small {

// x = A⁻¹ b for a small dense A [n, n] (row-major, copied) by Gaussian elimination with partial
// pivoting; `transpose` solves Aᵀ x = b.
template <class T>
void solve(const T* A, const T* b, std::int64_t n, bool transpose, T* x) {
  std::vector<T> m(static_cast<std::size_t>(n * n)), r(b, b + n);
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t j = 0; j < n; ++j) m[i * n + j] = transpose ? A[j * n + i] : A[i * n + j];
  for (std::int64_t col = 0; col < n; ++col) {
    std::int64_t pivot = col;
    for (std::int64_t i = col + 1; i < n; ++i)
      if (std::abs(m[i * n + col]) > std::abs(m[pivot * n + col])) pivot = i;
    if (pivot != col) {
      for (std::int64_t j = 0; j < n; ++j) std::swap(m[col * n + j], m[pivot * n + j]);
      std::swap(r[col], r[pivot]);
    }
    for (std::int64_t i = col + 1; i < n; ++i) {
      const T f = m[i * n + col] / m[col * n + col];
      for (std::int64_t j = col; j < n; ++j) m[i * n + j] -= f * m[col * n + j];
      r[i] -= f * r[col];
    }
  }
  for (std::int64_t i = n; i-- > 0;) {
    T s = r[i];
    for (std::int64_t j = i + 1; j < n; ++j) s -= m[i * n + j] * x[j];
    x[i] = s / m[i * n + i];
  }
}

// Whether the Cholesky factorisation of A's lower triangle exists (linalg_cholesky_ex's info == 0).
template <class T>
bool cholesky_exists(const T* A, std::int64_t n) {
  std::vector<T> L(static_cast<std::size_t>(n * n), T(0));
  for (std::int64_t j = 0; j < n; ++j) {
    T d = A[j * n + j];
    for (std::int64_t k = 0; k < j; ++k) d -= L[j * n + k] * L[j * n + k];
    if (!(d > T(0))) return false;
    L[j * n + j] = std::sqrt(d);
    for (std::int64_t i = j + 1; i < n; ++i) {
      T s = A[i * n + j];
      for (std::int64_t k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
      L[i * n + j] = s / L[j * n + j];
    }
  }
  return true;
}

// The least eigenvalue of a symmetric S [n, n] and its unit eigenvector (cyclic Jacobi).
template <class T>
T least_eigenpair(std::vector<T> S, std::int64_t n, std::vector<T>& v) {
  std::vector<T> V(static_cast<std::size_t>(n * n), T(0));
  for (std::int64_t i = 0; i < n; ++i) V[i * n + i] = T(1);
  for (int sweep = 0; sweep < 64; ++sweep) {
    T off = 0, scale = 0;
    for (std::int64_t i = 0; i < n; ++i)
      for (std::int64_t j = 0; j < n; ++j) (i == j ? scale : off) += S[i * n + j] * S[i * n + j];
    if (off <= scale * std::numeric_limits<T>::epsilon() * std::numeric_limits<T>::epsilon()) break;
    for (std::int64_t p = 0; p < n; ++p)
      for (std::int64_t q = p + 1; q < n; ++q) {
        if (S[p * n + q] == T(0)) continue;
        const T theta = (S[q * n + q] - S[p * n + p]) / (T(2) * S[p * n + q]);
        const T t = (theta >= 0 ? T(1) : T(-1)) / (std::abs(theta) + std::sqrt(theta * theta + T(1)));
        const T c = T(1) / std::sqrt(t * t + T(1)), s = t * c;
        for (std::int64_t k = 0; k < n; ++k) {  // S ← S J (columns p, q)
          const T kp = S[k * n + p], kq = S[k * n + q];
          S[k * n + p] = c * kp - s * kq;
          S[k * n + q] = s * kp + c * kq;
        }
        for (std::int64_t k = 0; k < n; ++k) {  // S ← Jᵀ S (rows p, q)
          const T pk = S[p * n + k], qk = S[q * n + k];
          S[p * n + k] = c * pk - s * qk;
          S[q * n + k] = s * pk + c * qk;
        }
        for (std::int64_t k = 0; k < n; ++k) {  // V ← V J
          const T kp = V[k * n + p], kq = V[k * n + q];
          V[k * n + p] = c * kp - s * kq;
          V[k * n + q] = s * kp + c * kq;
        }
      }
  }
  std::int64_t least = 0;
  for (std::int64_t i = 1; i < n; ++i)
    if (S[i * n + i] < S[least * n + least]) least = i;
  v.resize(static_cast<std::size_t>(n));
  for (std::int64_t k = 0; k < n; ++k) v[k] = V[k * n + least];
  return S[least * n + least];
}

}  // namespace athletes::small
