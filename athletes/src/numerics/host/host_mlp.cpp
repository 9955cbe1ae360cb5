#include "athletes/numerics/host_mlp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "athletes/numerics/host_gemm.hpp"
#include "athletes/numerics/vector_kernels.hpp"

namespace athletes {

namespace {

constexpr float kLeakySlope = 0.01f;  // torch.nn.LeakyReLU's default

// y = f(y + b) row by row; the last layer has no activation.
void add_bias_and_activate(float* y, std::int64_t rows, std::int64_t cols, const float* b, Activation a, bool last) {
  if (last) return vec::bias_identity(y, rows, cols, b);
  switch (a) {
    case Activation::tanh: return vec::bias_tanh(y, rows, cols, b);
    case Activation::relu: return vec::bias_leaky_relu(y, rows, cols, b, 0.0f);
    case Activation::leaky_relu: return vec::bias_leaky_relu(y, rows, cols, b, kLeakySlope);
    case Activation::softplus:  // β = 1, threshold 20
      vec::bias_identity(y, rows, cols, b);
      for (std::int64_t i = 0; i < rows * cols; ++i) y[i] = y[i] > 20.0f ? y[i] : std::log1p(std::exp(y[i]));
      return;
    case Activation::elu:  // α = 1
      vec::bias_identity(y, rows, cols, b);
      for (std::int64_t i = 0; i < rows * cols; ++i) y[i] = y[i] > 0.0f ? y[i] : std::expm1(y[i]);
      return;
  }
}

// δ ⊙= f'(x), written through the layer's output y = f(x): every activation here allows it.
void multiply_derivative(float* delta, const float* y, std::int64_t count, Activation a) {
  switch (a) {
    case Activation::tanh: return vec::mul_tanh_derivative(delta, y, count);
    case Activation::relu: return vec::mul_leaky_relu_derivative(delta, y, count, 0.0f);
    case Activation::leaky_relu: return vec::mul_leaky_relu_derivative(delta, y, count, kLeakySlope);
    case Activation::softplus:  // σ(x) = 1 − e^{−y}
      for (std::int64_t i = 0; i < count; ++i) delta[i] *= -std::expm1(-y[i]);
      return;
    case Activation::elu:  // 1 for x > 0, e^x = y + 1 otherwise
      for (std::int64_t i = 0; i < count; ++i) delta[i] = y[i] > 0.0f ? delta[i] : delta[i] * (y[i] + 1.0f);
      return;
  }
}

// Rows per product in backward(). OpenBLAS (0.3.21, SkylakeX) runs products of at most 10⁶
// multiply-adds through its small-matrix kernels, which skip packing: at 64 × 64 × 256 rows the two
// backward products took 30 + 20 µs whole and 14 + 13 µs in two blocks of 128 (this machine). Wider
// layers gain nothing from blocks of fewer than 32 rows, so they are left whole.
std::int64_t row_block(std::int64_t rows, std::int64_t fan_in, std::int64_t fan_out) {
  const std::int64_t small = 1000000 / std::max<std::int64_t>(fan_in * fan_out, 1);
  if (small < 32 || rows <= small) return std::max<std::int64_t>(rows, 1);
  const std::int64_t blocks = (rows + small - 1) / small;
  return (rows + blocks - 1) / blocks;
}

}  // namespace

HostMlp::HostMlp(std::vector<std::int64_t> widths, Activation activation) : widths_(std::move(widths)), activation_(activation) {
  if (widths_.size() < 2) throw std::invalid_argument("HostMlp: needs an input and an output width");
  for (std::size_t l = 0; l + 1 < widths_.size(); ++l) {
    weight_offsets_.push_back(parameter_count_);
    parameter_count_ += widths_[l] * widths_[l + 1];
    bias_offsets_.push_back(parameter_count_);
    parameter_count_ += widths_[l + 1];
  }
  outputs_.resize(widths_.size() - 1);
}

const float* HostMlp::forward(const float* params, const float* x, std::int64_t rows) {
  input_ = x;
  rows_ = rows;
  const float* in = x;
  const std::size_t layers = outputs_.size();
  for (std::size_t l = 0; l < layers; ++l) {
    const std::int64_t fan_in = widths_[l], fan_out = widths_[l + 1];
    auto& y = outputs_[l];
    y.resize(static_cast<std::size_t>(rows * fan_out));
    // Row-major y = x Wᵀ is column-major yᵀ = W xᵀ.
    host_gemm(true, false, fan_out, rows, fan_in, params + weight_offsets_[l], fan_in, in, fan_in, false, y.data(), fan_out);
    add_bias_and_activate(y.data(), rows, fan_out, params + bias_offsets_[l], activation_, l + 1 == layers);
    in = y.data();
  }
  return outputs_.back().data();
}

void HostMlp::backward(const float* params, const float* grad_output, float* grad, float* grad_input) {
  const std::int64_t rows = rows_;
  const std::size_t layers = outputs_.size();
  delta_.assign(grad_output, grad_output + rows * widths_.back());
  for (std::size_t l = layers; l-- > 0;) {
    const std::int64_t fan_in = widths_[l], fan_out = widths_[l + 1];
    const float* in = l == 0 ? input_ : outputs_[l - 1].data();
    // dW (row-major out × in) = δᵀ x: column-major dWᵀ = xᵀ δ, summed over row blocks (below).
    const std::int64_t block = row_block(rows, fan_in, fan_out);
    for (std::int64_t r = 0; r < rows; r += block)
      host_gemm(false, true, fan_in, fan_out, std::min(block, rows - r), in + r * fan_in, fan_in, delta_.data() + r * fan_out,
                fan_out, r > 0, grad + weight_offsets_[l], fan_in);
    vec::column_sums(delta_.data(), rows, fan_out, grad + bias_offsets_[l]);
    if (l == 0) {
      // dL/dx = δ W: column-major dxᵀ = Wᵀ δᵀ.
      if (grad_input) host_gemm(false, false, fan_in, rows, fan_out, params + weight_offsets_[l], fan_in, delta_.data(), fan_out, false, grad_input, fan_in);
      break;
    }
    // δ_below = (δ W) ⊙ f'(x_below): column-major δ_belowᵀ = Wᵀ δᵀ.
    delta_below_.resize(static_cast<std::size_t>(rows * fan_in));
    for (std::int64_t r = 0; r < rows; r += block)
      host_gemm(false, false, fan_in, std::min(block, rows - r), fan_out, params + weight_offsets_[l], fan_in,
                delta_.data() + r * fan_out, fan_out, false, delta_below_.data() + r * fan_in, fan_in);
    multiply_derivative(delta_below_.data(), outputs_[l - 1].data(), rows * fan_in, activation_);
    delta_.swap(delta_below_);
  }
}

}  // namespace athletes
