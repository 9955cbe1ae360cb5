#pragma once
// The loops HostMlp and FlatAdamW::step_host run over whole layers and parameter vectors,
// compiled apart (vector_kernels.cpp) with flags that let them vectorise — no errno or FP-trap
// semantics, FMA contraction — and in AVX-512, AVX2 and baseline versions picked at load time.
#include <cstdint>

namespace athletes::vec {

/// y[r, j] = f(y[r, j] + b[j]) for f = identity, tanh, relu or leaky relu (slope).
void bias_identity(float* y, std::int64_t rows, std::int64_t cols, const float* b);
void bias_tanh(float* y, std::int64_t rows, std::int64_t cols, const float* b);
void bias_leaky_relu(float* y, std::int64_t rows, std::int64_t cols, const float* b, float slope);  // 0: relu

/// δ ⊙= 1 − y² (tanh through its output).
void mul_tanh_derivative(float* delta, const float* y, std::int64_t n);
/// δ ⊙= [y > 0] + slope·[y ≤ 0] (relu with slope 0, leaky relu).
void mul_leaky_relu_derivative(float* delta, const float* y, std::int64_t n, float slope);

/// s[j] = Σ_r x[r, j].
void column_sums(const float* x, std::int64_t rows, std::int64_t cols, float* s);
/// Σ x_i² in double.
double sum_squares(const float* x, std::int64_t n);
void scale(float* x, std::int64_t n, float factor);

struct AdamWStep {
  float decay;                       // 1 − lr·weight_decay
  float beta1, one_minus_beta1;      // first moment
  float beta2, one_minus_beta2;      // second moment
  float sqrt_bias2, eps, step;       // √(1 − β₂ᵗ), ε, −lr / (1 − β₁ᵗ)
};
/// AdamW on flat buffers (torch.optim.AdamW's rule): p ← p·decay; m, v updated;
/// p += step · m / (√v / √bias2 + ε).
void adamw(float* p, float* m, float* v, const float* g, std::int64_t n, const AdamWStep& c);

/// The jet kernels' elementwise passes over distinct arrays (host_mlp_jet.cpp):
/// out = a·b;  out += a·b;  out += a·b·c;  out = a·b + c·d·e;  out += a·(b·c + d·e·f).
void multiply(const float* a, const float* b, float* out, std::int64_t n);
void add_product(const float* a, const float* b, float* out, std::int64_t n);
void add_triple(const float* a, const float* b, const float* c, float* out, std::int64_t n);
void product_plus_triple(const float* a, const float* b, const float* c, const float* d, const float* e, float* out, std::int64_t n);
void add_curvature_term(const float* a, const float* b, const float* c, const float* d, const float* e, const float* f, float* out,
                        std::int64_t n);

/// tanh to ~1e-7 relative (Taylor polynomial near 0, 1 − 2/(e^{2|x|} + 1) beyond; NaN stays NaN).
float tanh_approx(float x);

}  // namespace athletes::vec
