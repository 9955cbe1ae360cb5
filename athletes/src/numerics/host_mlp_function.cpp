#include "athletes/numerics/host_mlp_function.hpp"

#include <torch/torch.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "athletes/numerics/host_mlp.hpp"

namespace athletes {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

constexpr double kHostLeakySlope = 0.01;  // host_mlp.cpp's, torch.nn.LeakyReLU's default

// The forward's state, kept in the autograd context for the backward (an IValue capsule): the
// network with every layer's output, its flat parameters and the input it read.
struct KeptNetwork final : torch::CustomClassHolder {
  KeptNetwork(const std::vector<std::int64_t>& w, Activation activation) : widths(w), mlp(w, activation) {}
  std::vector<std::int64_t> widths;  // input, then each layer's output
  HostMlp mlp;
  std::vector<float> params;  // HostMlp's layout: W₀, b₀, W₁, b₁, …
  at::Tensor input;           // contiguous: HostMlp keeps its address
};

struct HostMlpFunction : torch::autograd::Function<HostMlpFunction> {
  static at::Tensor forward(AutogradContext* ctx, at::Tensor x, at::TensorList weights, at::TensorList biases, std::int64_t activation) {
    std::vector<std::int64_t> widths{x.size(1)};
    for (const at::Tensor& W : weights) widths.push_back(W.size(0));
    auto kept = c10::make_intrusive<KeptNetwork>(widths, static_cast<Activation>(activation));
    kept->params.reserve(static_cast<std::size_t>(kept->mlp.parameter_count()));
    for (std::size_t l = 0; l < weights.size(); ++l) {
      const float* W = weights[l].data_ptr<float>();
      const float* b = biases[l].data_ptr<float>();
      kept->params.insert(kept->params.end(), W, W + weights[l].numel());
      kept->params.insert(kept->params.end(), b, b + biases[l].numel());
    }
    kept->input = x.contiguous();
    const std::int64_t rows = x.size(0), out = widths.back();
    const float* y = kept->mlp.forward(kept->params.data(), kept->input.data_ptr<float>(), rows);
    at::Tensor result = at::empty({rows, out}, x.options());
    std::copy(y, y + rows * out, result.data_ptr<float>());
    ctx->saved_data["network"] = c10::IValue::make_capsule(kept);
    ctx->saved_data["layers"] = static_cast<std::int64_t>(weights.size());
    return result;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    // The tape goes with the first backward, as ATen's saved tensors do (dreaming's graph of ten
    // networks would otherwise keep every layer's outputs and adjoints until it is freed).
    const auto found = ctx->saved_data.find("network");
    if (found == ctx->saved_data.end())
      throw std::runtime_error("host_mlp: a second backward through the same graph (its tape went with the first; retain_graph is not supported)");
    const auto kept = c10::static_intrusive_pointer_cast<KeptNetwork>(found->second.toCapsule());
    ctx->saved_data.erase(found);
    const auto layers = static_cast<std::size_t>(ctx->saved_data["layers"].toInt());
    const at::Tensor g = grad_outputs[0].to(at::kFloat).contiguous();
    const at::Tensor& x = kept->input;
    at::Tensor grad = at::empty({kept->mlp.parameter_count()}, x.options());
    at::Tensor grad_input = ctx->needs_input_grad(0) ? at::empty_like(x) : at::Tensor();
    kept->mlp.backward(kept->params.data(), g.data_ptr<float>(), grad.data_ptr<float>(),
                       grad_input.defined() ? grad_input.data_ptr<float>() : nullptr);
    // One per forward argument: x, each weight, each bias, none for the activation.
    variable_list grads{grad_input};
    variable_list bias_grads;
    std::int64_t offset = 0;
    for (std::size_t l = 0; l < layers; ++l) {
      const std::int64_t width = kept->widths[l], out = kept->widths[l + 1];
      grads.push_back(grad.narrow(0, offset, out * width).view({out, width}));
      offset += out * width;
      bias_grads.push_back(grad.narrow(0, offset, out));
      offset += out;
    }
    grads.insert(grads.end(), bias_grads.begin(), bias_grads.end());
    grads.emplace_back();
    return grads;
  }
};

}  // namespace

bool host_mlp_serves(const at::Tensor& x, const MlpJetLayers& layers) {
  if (!x.defined() || !x.device().is_cpu() || x.scalar_type() != at::kFloat || x.dim() != 2) return false;
  if (layers.activation == Activation::leaky_relu && std::abs(layers.negative_slope - kHostLeakySlope) > 1e-12) return false;
  if (layers.weights.empty() || layers.weights.size() != layers.biases.size()) return false;
  std::int64_t width = x.size(1);
  for (std::size_t l = 0; l < layers.weights.size(); ++l) {
    const at::Tensor &W = layers.weights[l], &b = layers.biases[l];
    if (!W.defined() || !b.defined() || !W.device().is_cpu() || !b.device().is_cpu()) return false;
    if (W.scalar_type() != at::kFloat || b.scalar_type() != at::kFloat) return false;
    if (W.dim() != 2 || W.size(1) != width || b.numel() != W.size(0) || !W.is_contiguous() || !b.is_contiguous()) return false;
    width = W.size(0);
  }
  return true;
}

at::Tensor host_mlp(const at::Tensor& x, const MlpJetLayers& layers) {
  if (!host_mlp_serves(x, layers)) throw std::invalid_argument("host_mlp: inputs it does not serve (host_mlp_serves)");
  return HostMlpFunction::apply(x, at::TensorList(layers.weights), at::TensorList(layers.biases), static_cast<std::int64_t>(layers.activation));
}

}  // namespace athletes
