#pragma once
// A multilayer perceptron computed by hand on float32 host memory: forward, backward and the
// parameter gradient through BLAS products and plain loops, with no operator dispatch and no
// autograd graph. Why: PPO's networks hold ~5k parameters and see minibatches of 256 rows; there
// libtorch spends ~1 ms per SGD step dispatching ~130 small operators and this path ~0.2 ms on
// the arithmetic itself (bench/ppo_sps).
//
// Parameters are one flat buffer in torch::nn::Linear order, layer by layer: W (out × in,
// row-major), then b (out) — the layout FlatAdamW gives a Sequential of Linear layers.
#include <cstdint>
#include <vector>

#include "athletes/numerics/activation.hpp"

namespace athletes {

class HostMlp {
 public:
  /// widths: input, hidden..., output. The activation follows every layer but the last.
  HostMlp(std::vector<std::int64_t> widths, Activation activation);
  /// The widths of a network from `in` through `hidden` to `out` (the layers make_mlp builds).
  static std::vector<std::int64_t> layer_widths(std::int64_t in, const std::vector<std::int64_t>& hidden, std::int64_t out) {
    std::vector<std::int64_t> w{in};
    w.insert(w.end(), hidden.begin(), hidden.end());
    w.push_back(out);
    return w;
  }

  std::int64_t parameter_count() const { return parameter_count_; }
  std::int64_t input_width() const { return widths_.front(); }
  std::int64_t output_width() const { return widths_.back(); }
  const std::vector<std::int64_t>& widths() const { return widths_; }
  Activation activation() const { return activation_; }

  /// y [rows, out] of x [rows, in]; keeps x's address and every layer's output for backward().
  /// The result stays valid until the next forward().
  const float* forward(const float* params, const float* x, std::int64_t rows);
  /// dL/dθ (overwritten, same layout as params) for dL/dy [rows, out] of the last forward(), and
  /// dL/dx [rows, in] into grad_input when it is given.
  void backward(const float* params, const float* grad_output, float* grad, float* grad_input = nullptr);

 private:
  std::vector<std::int64_t> widths_;
  Activation activation_;
  std::int64_t parameter_count_ = 0;
  std::vector<std::int64_t> weight_offsets_, bias_offsets_;
  std::vector<std::vector<float>> outputs_;  // per layer, [rows, width]
  std::vector<float> delta_, delta_below_;
  const float* input_ = nullptr;
  std::int64_t rows_ = 0;
};

}  // namespace athletes
