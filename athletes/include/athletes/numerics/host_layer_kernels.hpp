#pragma once
// What the jet kernels on the host (LNNc's Lagrangian passes, the MLP jet) are built from:
// row-major products through BLAS, and an activation with its first three derivatives over a
// layer. Templated for float (training) and double (the parity tests). Includes ATen: for the
// kernels' .cpp files only, never for a public header.
#include <ATen/ATen.h>

#include <algorithm>
#include <cstdint>
#include <type_traits>

#include "athletes/numerics/activation.hpp"
#include "athletes/numerics/host_gemm.hpp"
#include "athletes/numerics/vector_kernels.hpp"

// Float32 products through host_gemm (our AVX-512 kernel or BLAS); float64 through Fortran BLAS.
extern "C" void dgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
                       const double* beta, double* c, const int* ldc);

namespace athletes {
namespace detail {
inline void column_major_gemm(const char* ta, const char* tb, int m, int n, int k, const float* a, int lda, const float* b,
                              int ldb, bool accumulate, float* c, int ldc) {
  host_gemm(*ta == 'T', *tb == 'T', m, n, k, a, lda, b, ldb, accumulate, c, ldc);
}
inline void column_major_gemm(const char* ta, const char* tb, int m, int n, int k, const double* a, int lda, const double* b,
                              int ldb, bool accumulate, double* c, int ldc) {
  const double one = 1, beta = accumulate ? 1.0 : 0.0;
  dgemm_(ta, tb, &m, &n, &k, &one, a, &lda, b, &ldb, &beta, c, &ldc);
}
}  // namespace detail

/// Row-major C [m, n] (+)= op(A) op(B): column-major BLAS computes Cᵀ = op(B)ᵀ op(A)ᵀ.
template <class T>
void row_major_gemm(bool ta, bool tb, std::int64_t m, std::int64_t n, std::int64_t k, const T* A, const T* B, bool accumulate,
                    T* C) {
  if (m == 0 || n == 0) return;
  if (k == 0) {
    if (!accumulate) std::fill(C, C + m * n, T(0));
    return;
  }
  const int mi = static_cast<int>(m), ni = static_cast<int>(n), ki = static_cast<int>(k);
  detail::column_major_gemm(tb ? "T" : "N", ta ? "T" : "N", ni, mi, ki, B, tb ? ki : ni, A, ta ? mi : ki, accumulate, C, ni);
}

/// σ and its first three derivatives over a layer [B, H] whose pre-activations without the bias
/// are in h. The transcendental part goes through ATen's vectorised CPU kernel (one call; scalar
/// exp/log1p per element took 5.7 % of a default LBPO run, perf), the rest is one fused pass
/// (composing the derivatives of ATen ops took ~10 calls and 6 % of a run). Each activation as
/// torch's (Softplus β 1 with threshold 20, ELU α 1, LeakyReLU `slope`) and as the jet ops
/// (jet.cpp) differentiate it: the derivatives are those of the smooth branch on either side of
/// a kink. h gets σ only where it is used (`value`); otherwise it is left as scratch.
template <class T>
void activation_derivatives(Activation act, double slope, const T* bias, std::int64_t B, std::int64_t H, bool value, T* h, T* d1,
                            T* d2, T* d3) {
  const std::int64_t n = B * H;
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t j = 0; j < H; ++j) h[b * H + j] += bias[j];
  const auto options = at::TensorOptions().dtype(std::is_same_v<T, float> ? at::kFloat : at::kDouble);
  auto view = [&](T* p) { return at::from_blob(p, {n}, options); };
  switch (act) {
    case Activation::tanh: {
      at::Tensor t = view(h);
      at::tanh_(t);
      for (std::int64_t i = 0; i < n; ++i) {
        const T t = h[i], g1 = 1 - t * t;
        d1[i] = g1;
        d2[i] = -2 * t * g1;
        d3[i] = g1 * (6 * t * t - 2);
      }
      return;
    }
    case Activation::softplus: {
      at::Tensor sigma = view(d1), softplus = view(d2);
      at::sigmoid_out(sigma, view(h));
      if (value) {
        at::softplus_out(softplus, view(h), 1, 20);
        std::copy(d2, d2 + n, h);
      }
      for (std::int64_t i = 0; i < n; ++i) {
        const T s = d1[i], g2 = s * (1 - s);
        d2[i] = g2;
        d3[i] = g2 * (1 - 2 * s);
      }
      return;
    }
    case Activation::elu: {
      for (std::int64_t i = 0; i < n; ++i) d1[i] = std::min(h[i], T(0));
      at::Tensor negative_part = view(d1);
      at::exp_(negative_part);
      for (std::int64_t i = 0; i < n; ++i) {
        const bool positive = h[i] > 0;
        const T e = d1[i];
        if (value) h[i] = positive ? h[i] : e - 1;
        d1[i] = positive ? T(1) : e;
        d2[i] = positive ? T(0) : e;
        d3[i] = d2[i];
      }
      return;
    }
    case Activation::relu:
    case Activation::leaky_relu: {
      const T s = act == Activation::relu ? T(0) : static_cast<T>(slope);
      for (std::int64_t i = 0; i < n; ++i) {
        const bool positive = h[i] > 0;
        if (value) h[i] = positive ? h[i] : s * h[i];
        d1[i] = positive ? T(1) : s;
        d2[i] = 0;
        d3[i] = 0;
      }
      return;
    }
  }
}

namespace elementwise {

/// The jet kernels' elementwise passes over distinct arrays (restrict: no output may alias an
/// input): float through the vectorised kernels (vector_kernels.hpp: AVX2/AVX-512 clones; inlined
/// loops did not vectorise, measured 8 % of a dreaming step), double (the parity tests) as plain
/// loops of the same formulas.
template <class T>
void multiply(std::int64_t n, const T* a, const T* b, T* out) {
  for (std::int64_t i = 0; i < n; ++i) out[i] = a[i] * b[i];
}
template <class T>
void add_product(std::int64_t n, const T* a, const T* b, T* out) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * b[i];
}
template <class T>
void add_triple(std::int64_t n, const T* a, const T* b, const T* c, T* out) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * b[i] * c[i];
}
template <class T>
void product_plus_triple(std::int64_t n, const T* a, const T* b, const T* c, const T* d, const T* e, T* out) {
  for (std::int64_t i = 0; i < n; ++i) out[i] = a[i] * b[i] + c[i] * d[i] * e[i];
}
template <class T>
void add_curvature_term(std::int64_t n, const T* a, const T* b, const T* c, const T* d, const T* e, const T* f, T* out) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * (b[i] * c[i] + d[i] * e[i] * f[i]);
}
inline void multiply(std::int64_t n, const float* a, const float* b, float* out) { vec::multiply(a, b, out, n); }
inline void add_product(std::int64_t n, const float* a, const float* b, float* out) { vec::add_product(a, b, out, n); }
inline void add_triple(std::int64_t n, const float* a, const float* b, const float* c, float* out) { vec::add_triple(a, b, c, out, n); }
inline void product_plus_triple(std::int64_t n, const float* a, const float* b, const float* c, const float* d, const float* e, float* out) {
  vec::product_plus_triple(a, b, c, d, e, out, n);
}
inline void add_curvature_term(std::int64_t n, const float* a, const float* b, const float* c, const float* d, const float* e, const float* f,
                        float* out) {
  vec::add_curvature_term(a, b, c, d, e, f, out, n);
}

}  // namespace elementwise

}  // namespace athletes
