// An MLP's forward pass on HostMlp as an autograd function (host_mlp_function.hpp) against the
// same network composed of ATen ops in float64: the output, and the gradient of a functional of
// it in the input and in every weight and bias; where it declines to serve.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "athletes/numerics/host_mlp_function.hpp"

using namespace athletes;

namespace {

double relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a.to(at::kDouble) - b).abs().max() / b.abs().max().clamp_min(1e-300)).item<double>();
}

at::Tensor activate(const at::Tensor& x, Activation a, double slope) {
  switch (a) {
    case Activation::tanh: return at::tanh(x);
    case Activation::relu: return at::relu(x);
    case Activation::leaky_relu: return at::leaky_relu(x, slope);
    case Activation::softplus: return at::softplus(x, 1.0, 20.0);
    case Activation::elu: return at::elu(x);
  }
  throw std::logic_error("unknown activation");
}

at::Tensor reference(at::Tensor h, const MlpJetLayers& net) {
  for (std::size_t l = 0; l < net.weights.size(); ++l) {
    h = at::linear(h, net.weights[l], net.biases[l]);
    if (l + 1 < net.weights.size()) h = activate(h, net.activation, net.negative_slope);
  }
  return h;
}

MlpJetLayers random_network(const std::vector<std::int64_t>& widths, Activation activation, at::ScalarType dtype) {
  MlpJetLayers net{{}, {}, activation, 0.01};
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    net.weights.push_back((at::randn({widths[l + 1], widths[l]}, at::kDouble) / std::sqrt(double(widths[l]))).to(dtype).requires_grad_());
    net.biases.push_back((0.3 * at::randn({widths[l + 1]}, at::kDouble)).to(dtype).requires_grad_());
  }
  return net;
}

MlpJetLayers as_double(const MlpJetLayers& net) {
  MlpJetLayers d{{}, {}, net.activation, net.negative_slope};
  for (const auto& W : net.weights) d.weights.push_back(W.detach().to(at::kDouble).requires_grad_());
  for (const auto& b : net.biases) d.biases.push_back(b.detach().to(at::kDouble).requires_grad_());
  return d;
}

}  // namespace

TEST_CASE("host_mlp gives the composed network's output and gradients", "[nn][host_mlp]") {
  torch::manual_seed(3);
  const std::vector<std::vector<std::int64_t>> shapes{{3, 64, 64, 1}, {4, 64, 64, 1}, {5, 17, 2}, {2, 33, 7, 3}};
  for (const Activation activation :
       {Activation::tanh, Activation::relu, Activation::leaky_relu, Activation::softplus, Activation::elu})
    for (const auto& widths : shapes)
      for (const std::int64_t rows : {1, 7, 1024}) {
        INFO("activation " << static_cast<int>(activation) << ", " << widths.size() - 1 << " layers, input " << widths.front()
                           << ", rows " << rows);
        const MlpJetLayers net = random_network(widths, activation, at::kFloat);
        const MlpJetLayers net64 = as_double(net);
        // Pre-activations up to ~±25 reach softplus's threshold and both sides of every kink.
        const at::Tensor x = (3 * at::randn({rows, widths.front()})).requires_grad_();
        const at::Tensor x64 = x.detach().to(at::kDouble).requires_grad_();
        REQUIRE(host_mlp_serves(x, net));
        const at::Tensor y = host_mlp(x, net), y64 = reference(x64, net64);
        CHECK(relative(y, y64) < 1e-5);
        const at::Tensor w = at::randn(y.sizes(), at::kDouble);
        (y.to(at::kDouble) * w).sum().backward();
        (y64 * w).sum().backward();
        CHECK(relative(x.grad(), x64.grad()) < 1e-5);
        for (std::size_t l = 0; l < net.weights.size(); ++l) {
          INFO("layer " << l);
          CHECK(relative(net.weights[l].grad(), net64.weights[l].grad()) < 1e-5);
          CHECK(relative(net.biases[l].grad(), net64.biases[l].grad()) < 1e-5);
        }
      }
}

TEST_CASE("host_mlp leaves the input's gradient alone when it needs none, and declines what it does not compute", "[nn][host_mlp]") {
  torch::manual_seed(4);
  const MlpJetLayers net = random_network({3, 8, 1}, Activation::tanh, at::kFloat);
  const at::Tensor x = at::randn({5, 3});
  host_mlp(x, net).sum().backward();
  CHECK(!x.grad().defined());
  CHECK(net.weights[0].grad().defined());
  CHECK(!host_mlp_serves(x.to(at::kDouble), as_double(net)));  // float32 only
  MlpJetLayers steeper = net;
  steeper.activation = Activation::leaky_relu;
  steeper.negative_slope = 0.2;  // HostMlp's slope is torch's default, 0.01
  CHECK(!host_mlp_serves(x, steeper));
  CHECK(!host_mlp_serves(at::randn({5, 4}), net));  // widths that do not chain
  MlpJetLayers strided = net;
  strided.weights[0] = at::randn({3, 8}).t();
  CHECK(!host_mlp_serves(x, strided));
  CHECK_THROWS_AS(host_mlp(x.to(at::kDouble), net), std::invalid_argument);
  // Its tape goes with the first backward: a second one through the same graph is refused.
  const at::Tensor y = host_mlp(x, net).sum();
  y.backward({}, /*retain_graph=*/true);
  CHECK_THROWS_WITH(y.backward(), Catch::Contains("second backward"));
}
