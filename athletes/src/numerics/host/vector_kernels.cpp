#include "athletes/numerics/vector_kernels.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

// AVX-512 and AVX2 versions beside the baseline one, the best chosen when the library loads.
#define ATHLETES_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#if !defined(__x86_64__)
#undef ATHLETES_VECTOR_CLONES
#define ATHLETES_VECTOR_CLONES
#endif

namespace athletes::vec {

// Inlined into the clones' loops (a call would stop them vectorising); branch-free.
static inline float tanh_inline(float x) {
  const float a = std::min(std::fabs(x), 9.0f);  // tanh(9) is 1 in float; std::min keeps NaN
  // |x| < 0.55: the odd Taylor series up to x^15 (next term < 3e-8 relative).
  const float a2 = a * a;
  float p = 929569.0f / 638512875.0f;
  p = p * a2 - 21844.0f / 6081075.0f;
  p = p * a2 + 1382.0f / 155925.0f;
  p = p * a2 - 62.0f / 2835.0f;
  p = p * a2 + 17.0f / 315.0f;
  p = p * a2 - 2.0f / 15.0f;
  p = p * a2 + 1.0f / 3.0f;
  const float small = a - a * a2 * p;
  // Otherwise 1 − 2/(e^{2a} + 1), with e^{2a} = 2^k·e^r, |r| ≤ ln2/2 (Cody–Waite split of ln 2).
  const float t = 2.0f * a;
  const float k = (t * 1.44269504088896341f + 12582912.0f) - 12582912.0f;  // round to nearest
  const float r = (t - k * 0.693145751953125f) - k * 1.428606765330187045e-06f;
  float e = 1.0f / 5040.0f;
  e = e * r + 1.0f / 720.0f;
  e = e * r + 1.0f / 120.0f;
  e = e * r + 1.0f / 24.0f;
  e = e * r + 1.0f / 6.0f;
  e = e * r + 0.5f;
  e = e * r + 1.0f;
  e = e * r + 1.0f;
  const float two_k = std::bit_cast<float>((static_cast<std::int32_t>(k) + 127) << 23);
  const float large = 1.0f - 2.0f / (e * two_k + 1.0f);
  const float v = a < 0.55f ? small : large;
  return std::bit_cast<float>(std::bit_cast<std::uint32_t>(v) | (std::bit_cast<std::uint32_t>(x) & 0x80000000u));
}

float tanh_approx(float x) { return tanh_inline(x); }

ATHLETES_VECTOR_CLONES void bias_identity(float* y, std::int64_t rows, std::int64_t cols, const float* b) {
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t j = 0; j < cols; ++j) y[r * cols + j] += b[j];
}

ATHLETES_VECTOR_CLONES void bias_tanh(float* y, std::int64_t rows, std::int64_t cols, const float* b) {
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t j = 0; j < cols; ++j) y[r * cols + j] = tanh_inline(y[r * cols + j] + b[j]);
}

ATHLETES_VECTOR_CLONES void bias_leaky_relu(float* y, std::int64_t rows, std::int64_t cols, const float* b, float slope) {
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t j = 0; j < cols; ++j) {
      const float x = y[r * cols + j] + b[j];
      y[r * cols + j] = x > 0.0f ? x : x * slope;
    }
}

ATHLETES_VECTOR_CLONES void mul_tanh_derivative(float* delta, const float* y, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) delta[i] *= 1.0f - y[i] * y[i];
}

ATHLETES_VECTOR_CLONES void mul_leaky_relu_derivative(float* delta, const float* y, std::int64_t n, float slope) {
  for (std::int64_t i = 0; i < n; ++i) delta[i] = y[i] > 0.0f ? delta[i] : delta[i] * slope;
}

ATHLETES_VECTOR_CLONES void column_sums(const float* x, std::int64_t rows, std::int64_t cols, float* s) {
  for (std::int64_t j = 0; j < cols; ++j) s[j] = 0.0f;
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t j = 0; j < cols; ++j) s[j] += x[r * cols + j];
}

ATHLETES_VECTOR_CLONES double sum_squares(const float* x, std::int64_t n) {
  // Eight running sums, so the loop vectorises without reassociating one sum.
  double lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::int64_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) lanes[k] += static_cast<double>(x[i + k]) * x[i + k];
  double s = 0;
  for (; i < n; ++i) s += static_cast<double>(x[i]) * x[i];
  for (double lane : lanes) s += lane;
  return s;
}

ATHLETES_VECTOR_CLONES void scale(float* x, std::int64_t n, float factor) {
  for (std::int64_t i = 0; i < n; ++i) x[i] *= factor;
}

ATHLETES_VECTOR_CLONES void adamw(float* p, float* m, float* v, const float* g, std::int64_t n, const AdamWStep& c) {
  for (std::int64_t i = 0; i < n; ++i) {
    p[i] *= c.decay;
    m[i] = m[i] * c.beta1 + c.one_minus_beta1 * g[i];
    v[i] = v[i] * c.beta2 + c.one_minus_beta2 * (g[i] * g[i]);
    p[i] += c.step * (m[i] / (std::sqrt(v[i]) / c.sqrt_bias2 + c.eps));
  }
}

// The jet kernels' passes (host_mlp_jet.cpp). Restrict: the operands are distinct slots.
ATHLETES_VECTOR_CLONES void multiply(const float* __restrict a, const float* __restrict b, float* __restrict out, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) out[i] = a[i] * b[i];
}

ATHLETES_VECTOR_CLONES void add_product(const float* __restrict a, const float* __restrict b, float* __restrict out, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * b[i];
}

ATHLETES_VECTOR_CLONES void add_triple(const float* __restrict a, const float* __restrict b, const float* __restrict c,
                                       float* __restrict out, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * b[i] * c[i];
}

ATHLETES_VECTOR_CLONES void product_plus_triple(const float* __restrict a, const float* __restrict b, const float* __restrict c,
                                                const float* __restrict d, const float* __restrict e, float* __restrict out,
                                                std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) out[i] = a[i] * b[i] + c[i] * d[i] * e[i];
}

ATHLETES_VECTOR_CLONES void add_curvature_term(const float* __restrict a, const float* __restrict b, const float* __restrict c,
                                               const float* __restrict d, const float* __restrict e, const float* __restrict f,
                                               float* __restrict out, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) out[i] += a[i] * (b[i] * c[i] + d[i] * e[i] * f[i]);
}

}  // namespace athletes::vec
