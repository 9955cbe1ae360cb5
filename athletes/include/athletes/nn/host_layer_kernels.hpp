#pragma once
// What the jet kernels on the host (LNNc's Lagrangian passes, the MLP jet) are built from:
// row-major products through BLAS, and an activation with its first three derivatives over a
// layer. Templated for float (training) and double (the parity tests). Includes ATen: for the
// kernels' .cpp files only, never for a public header.
#include <ATen/ATen.h>

#include <algorithm>
#include <cstdint>
#include <type_traits>

#include "athletes/nn/activation.hpp"
#include "athletes/nn/host_mlp.hpp"

// Float32 products through host_mlp's host_gemm; float64 through Fortran BLAS.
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
/// are in h, through ATen's vectorised CPU kernels (scalar exp/log1p per element took 5.7 % of a
/// default LBPO run, perf). Each activation as torch's (Softplus β 1 with threshold 20, ELU α 1,
/// LeakyReLU `slope`) and as the jet ops (jet.cpp) differentiate it: the derivatives are those
/// of the smooth branch on either side of a kink. h gets σ only where it is used (`value`).
template <class T>
void activation_derivatives(Activation act, double slope, const T* bias, std::int64_t B, std::int64_t H, bool value, T* h, T* d1,
                            T* d2, T* d3) {
  const auto options = at::TensorOptions().dtype(std::is_same_v<T, float> ? at::kFloat : at::kDouble);
  auto view = [&](T* p) { return at::from_blob(p, {B, H}, options); };
  const at::Tensor a = view(h) + at::from_blob(const_cast<T*>(bias), {H}, options);
  switch (act) {
    case Activation::softplus: {
      const at::Tensor sigma = at::sigmoid(a), g2 = sigma * (1 - sigma);
      if (value) view(h).copy_(at::softplus(a));
      view(d1).copy_(sigma);
      view(d3).copy_(g2 * (1 - 2 * sigma));
      view(d2).copy_(g2);
      return;
    }
    case Activation::tanh: {
      const at::Tensor tanh = at::tanh(a), g1 = 1 - tanh * tanh;
      view(h).copy_(tanh);
      view(d1).copy_(g1);
      view(d2).copy_(-2 * tanh * g1);
      view(d3).copy_(g1 * (6 * tanh * tanh - 2));
      return;
    }
    case Activation::elu: {
      const at::Tensor positive = a > 0, e = at::exp(at::clamp_max(a, 0));
      const at::Tensor curved = at::where(positive, at::zeros_like(e), e);
      if (value) view(h).copy_(at::elu(a));
      view(d1).copy_(at::where(positive, at::ones_like(e), e));
      view(d2).copy_(curved);
      view(d3).copy_(curved);
      return;
    }
    case Activation::relu:
    case Activation::leaky_relu: {
      const double s = act == Activation::relu ? 0.0 : slope;
      if (value) view(h).copy_(at::leaky_relu(a, s));
      view(d1).copy_(at::where(a > 0, at::ones_like(a), at::full_like(a, s)));
      view(d2).zero_();
      view(d3).zero_();
      return;
    }
  }
}

}  // namespace athletes
