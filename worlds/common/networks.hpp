#pragma once
// The layers world models are built from, with one forward definition for plain tensors and for
// jets (athletes/numerics/jet.hpp), so the Lagrangian network's derivatives come from the same code that
// computes its value. Included only by .cpp files (they use the torch precompiled header).
#include <ATen/ATen.h>
#include <torch/nn/module.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "athletes/config/types.hpp"
#include "athletes/numerics/jet.hpp"
#include "athletes/numerics/activation.hpp"

namespace athletes {


template <class V>
V activate(const V& x, Activation a) {
  switch (a) {
    case Activation::relu: return ops::relu(x);
    case Activation::softplus: return ops::softplus(x);
    case Activation::tanh: return ops::tanh(x);
    case Activation::leaky_relu: return ops::leaky_relu(x);
    case Activation::elu: return ops::elu(x);
  }
  return x;
}

/// What a forward pass may do besides computing: dropout (training only) with its generator.
/// What training forward passes report besides their outputs, until the loss takes it: sums of
/// statistics (LNNc: how many mass matrices were not positive definite) and a penalty term.
struct TrainingDiagnostics {
  std::map<std::string, double> sums;
  at::Tensor penalty;  // added to the loss when defined
};

struct ForwardMode {
  bool training = false;
  at::Generator* generator = nullptr;
  TrainingDiagnostics* diagnostics = nullptr;  // training passes only
};

/// The root module of a world model's layers: `add("member0.block1.fc.weight", w)` registers w
/// as `weight` of the submodule member0.block1.fc (created on first use), so that save/load and
/// to(device) recurse and checkpoint keys keep the hierarchy. `in_order()` lists the parameters
/// in the order they were added (the flat optimizer's layout, independent of the tree's walk).
class ParameterTree : public torch::nn::Module {
 public:
  explicit ParameterTree(std::string name) : torch::nn::Module(std::move(name)) {}
  at::Tensor add(const std::string& dotted, at::Tensor value) {
    torch::nn::Module* at = this;
    std::size_t start = 0;
    for (std::size_t dot = dotted.find('.'); dot != std::string::npos; dot = dotted.find('.', start)) {
      const std::string part = dotted.substr(start, dot - start);
      const auto children = at->named_children();
      const auto* found = children.find(part);
      at = found ? found->get() : at->register_module(part, std::make_shared<torch::nn::Module>(part)).get();
      start = dot + 1;
    }
    at::Tensor p = at->register_parameter(dotted.substr(start), std::move(value));
    in_order_.push_back(p);
    return p;
  }
  const std::vector<at::Tensor>& in_order() const { return in_order_; }

 private:
  std::vector<at::Tensor> in_order_;
};

/// y = x Wᵀ + b with PyTorch's default initialisation U(−1/√in, 1/√in), drawn from `gen`.
struct Dense {
  at::Tensor W, b;

  Dense() = default;
  Dense(at::Tensor weight, at::Tensor bias) : W(std::move(weight)), b(std::move(bias)) {}
  Dense(ParameterTree& owner, const std::string& name, std::int64_t in, std::int64_t out, at::Generator& gen,
        double gain = 1.0) {
    const double bound = gain / std::sqrt(static_cast<double>(in));
    W = owner.add(name + ".weight", (at::rand({out, in}, gen) * 2 - 1) * bound);
    b = owner.add(name + ".bias", (at::rand({out}, gen) * 2 - 1) * bound);
  }
  template <class V>
  V operator()(const V& x) const {
    return ops::linear(x, W, b);
  }
};

/// Hidden layers with an activation, then a linear output.
struct Mlp {
  std::vector<Dense> layers;
  Activation activation = Activation::relu;

  Mlp() = default;
  Mlp(ParameterTree& owner, const std::string& name, std::int64_t in, const std::vector<std::int64_t>& hidden,
      std::int64_t out, Activation act, at::Generator& gen, double output_gain = 1.0)
      : activation(act) {
    std::int64_t width = in;
    for (std::size_t i = 0; i < hidden.size(); ++i) {
      layers.emplace_back(owner, name + "." + std::to_string(i), width, hidden[i], gen);
      width = hidden[i];
    }
    layers.emplace_back(owner, name + ".out", width, out, gen, output_gain);
  }
  template <class V>
  V operator()(const V& x) const {
    V h = x;
    for (std::size_t i = 0; i + 1 < layers.size(); ++i) h = activate(layers[i](h), activation);
    return layers.back()(h);
  }
};

/// The thesis's "MobileNet-like" block: Linear → Softplus → LayerNorm → Dropout, a
/// squeeze-and-excitation gate h · sigmoid(W2 softplus(W1 h)) (Softplus keeps second
/// derivatives alive), and a residual connection (projected when the width changes).
struct Block {
  Dense fc, squeeze, excite, projection;
  at::Tensor gamma, beta;
  double dropout = 0.0;
  bool project = false;

  Block() = default;
  Block(ParameterTree& owner, const std::string& name, std::int64_t in, std::int64_t out, std::int64_t se_ratio,
        double p, at::Generator& gen)
      : dropout(p), project(in != out) {
    fc = Dense(owner, name + ".fc", in, out, gen);
    gamma = owner.add(name + ".norm.weight", at::ones({out}));
    beta = owner.add(name + ".norm.bias", at::zeros({out}));
    const std::int64_t squeezed = std::max<std::int64_t>(1, out / se_ratio);
    squeeze = Dense(owner, name + ".se.squeeze", out, squeezed, gen);
    excite = Dense(owner, name + ".se.excite", squeezed, out, gen);
    if (project) projection = Dense(owner, name + ".projection", in, out, gen);
  }
  template <class V>
  V operator()(const V& x, const ForwardMode& mode) const {
    V h = ops::layer_norm(ops::softplus(fc(x)), gamma, beta);
    if (mode.training && dropout > 0) {
      auto keep = at::bernoulli(at::full({1, gamma.size(0)}, 1 - dropout), *mode.generator).to(gamma.device()) / (1 - dropout);
      h = ops::mask(h, keep.expand({batch_of(x), gamma.size(0)}).to(gamma.scalar_type()));
    }
    h = ops::mul(h, ops::sigmoid(excite(ops::softplus(squeeze(h)))));
    return ops::add(h, project ? projection(x) : x);
  }

 private:
  static std::int64_t batch_of(const at::Tensor& x) { return x.size(0); }
  static std::int64_t batch_of(const Jet& x) { return x.value.size(0); }
};

/// An input layer, blocks of a constant width, and a linear output.
struct BlockStack {
  std::vector<Block> blocks;
  Dense output;

  BlockStack() = default;
  BlockStack(ParameterTree& owner, const std::string& name, std::int64_t in, const std::vector<std::int64_t>& hidden,
             std::int64_t out, std::int64_t se_ratio, double dropout, at::Generator& gen, double output_gain = 1.0) {
    std::int64_t width = in;
    for (std::size_t i = 0; i < hidden.size(); ++i) {
      blocks.emplace_back(owner, name + ".block" + std::to_string(i), width, hidden[i], se_ratio, dropout, gen);
      width = hidden[i];
    }
    output = Dense(owner, name + ".out", width, out, gen, output_gain);
  }
  template <class V>
  V operator()(const V& x, const ForwardMode& mode) const {
    V h = x;
    for (const auto& b : blocks) h = b(h, mode);
    return output(h);
  }
};

}  // namespace athletes
