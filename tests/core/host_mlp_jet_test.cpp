// The MLP jet on the host kernels (host_mlp_jet.hpp) against the jet ops' composition, the
// reference: values, derivatives and the gradient of a functional of the output jet in every
// parameter and every part of the input jet. The forward-over-reverse Hessian of an MLP and its
// output map (host_mlp_hessian.hpp) against autograd's double backward of the same function.
#include <catch2/catch.hpp>
#include <cstring>
#include <torch/torch.h>

#include "athletes/config/types.hpp"
#include "athletes/numerics/derivatives.hpp"
#include "athletes/numerics/jet.hpp"
#include "athletes/numerics/host_mlp_hessian.hpp"
#include "athletes/numerics/host_mlp_jet.hpp"

using namespace athletes;

namespace {

double relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-300)).item<double>();
}

Jet activate(const Jet& x, Activation a, double slope) {
  switch (a) {
    case Activation::tanh: return ops::tanh(x);
    case Activation::relu: return ops::relu(x);
    case Activation::leaky_relu: return ops::leaky_relu(x, slope);
    case Activation::softplus: return ops::softplus(x);
    case Activation::elu: return ops::elu(x);
  }
  throw std::logic_error("unknown activation");
}

Jet reference_jet(Jet h, const MlpJetLayers& net) {
  for (std::size_t l = 0; l < net.weights.size(); ++l) {
    h = ops::linear(h, net.weights[l], net.biases[l]);
    if (l + 1 < net.weights.size()) h = activate(h, net.activation, net.negative_slope);
  }
  return h;
}

MlpJetLayers random_mlp(const std::vector<std::int64_t>& widths, Activation activation, at::ScalarType dtype) {
  MlpJetLayers net{{}, {}, activation, 0.05};
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    // Steep enough that σ's curvature matters; biases spread the units over both sides of a kink.
    net.weights.push_back((at::randn({widths[l + 1], widths[l]}, dtype) * (1.5 / std::sqrt(double(widths[l])))).requires_grad_(true));
    net.biases.push_back((at::randn({widths[l + 1]}, dtype) * 0.5).requires_grad_(true));
  }
  return net;
}

// The same network in float32, its parameters leaves of their own.
MlpJetLayers to_float32(const MlpJetLayers& net) {
  MlpJetLayers copy = net;
  for (auto* list : {&copy.weights, &copy.biases})
    for (auto& p : *list) p = p.detach().to(at::kFloat).requires_grad_(true);
  return copy;
}

// An input jet whose parts are leaves of their own (any tangents, symmetric curvatures).
struct InputJet {
  at::Tensor value, jacobian, hessian;
  Jet jet(bool with_hessian) const {
    return {value, jacobian, with_hessian ? 0.5 * (hessian + hessian.transpose(2, 3)) : at::Tensor()};
  }
};

InputJet random_input(std::int64_t B, std::int64_t I, std::int64_t K, at::ScalarType dtype) {
  return {at::randn({B, I}, dtype).requires_grad_(true), at::randn({B, I, K}, dtype).requires_grad_(true),
          at::randn({B, I, K, K}, dtype).requires_grad_(true)};
}

// A random linear functional of a jet's value, Jacobian and Hessian.
struct Functional {
  at::Tensor value, jacobian, hessian;
};
Functional random_functional(const Jet& like) {
  return {at::randn_like(like.value), at::randn_like(like.jacobian), at::randn_like(like.hessian_or_zeros())};
}

// Its gradient at j in every weight, every bias and every part of the input jet (zero where j
// does not depend on one: a ReLU network's output on the input's curvature, for instance).
at::Tensor gradient(const Jet& j, const Functional& w, const MlpJetLayers& net, const InputJet& in, bool with_hessian) {
  const at::Tensor s = (j.value * w.value).sum() + (j.jacobian * w.jacobian).sum() + (j.hessian_or_zeros() * w.hessian).sum();
  std::vector<at::Tensor> wrt = net.weights;
  wrt.insert(wrt.end(), net.biases.begin(), net.biases.end());
  wrt.push_back(in.value);
  wrt.push_back(in.jacobian);
  if (with_hessian) wrt.push_back(in.hessian);
  const std::vector<at::Tensor> grads = torch::autograd::grad({s}, wrt, {}, true, false, /*allow_unused=*/true);
  std::vector<at::Tensor> flat;
  for (std::size_t i = 0; i < grads.size(); ++i)
    flat.push_back(grads[i].defined() ? grads[i].reshape({-1}) : at::zeros({wrt[i].numel()}, wrt[i].options()));
  return at::cat(flat);
}

}  // namespace

TEST_CASE("the MLP jet on the host kernels equals the jet ops' composition, values and gradients (float64)", "[jets][host]") {
  at::manual_seed(11);
  for (const Activation activation : {Activation::tanh, Activation::softplus, Activation::elu, Activation::relu, Activation::leaky_relu}) {
    for (const std::int64_t K : {1, 2, 4}) {
      for (const bool with_hessian : {true, false}) {
        INFO(config::name_of(activation) << " K " << K << " input hessian " << with_hessian);
        const MlpJetLayers net = random_mlp({3, 16, 12, 2}, activation, at::kDouble);
        const InputJet in = random_input(40, 3, K, at::kDouble);
        REQUIRE(host_mlp_jet_serves(in.jet(with_hessian), net));
        const Jet host = host_mlp_jet(in.jet(with_hessian), net), reference = reference_jet(in.jet(with_hessian), net);
        CHECK(relative(host.value, reference.value) <= 1e-13);
        CHECK(relative(host.jacobian, reference.jacobian) <= 1e-12);
        CHECK(relative(host.hessian, reference.hessian_or_zeros()) <= 1e-12);
        const Functional w = random_functional(host);
        const double g = relative(gradient(host, w, net, in, with_hessian), gradient(reference, w, net, in, with_hessian));
        INFO("gradient " << g);
        CHECK(g <= 1e-11);
      }
    }
  }
}

TEST_CASE("the MLP jet without grad mode (planning's path) gives the autograd function's numbers bit for bit", "[jets][host]") {
  at::manual_seed(13);
  auto same_bits = [](const at::Tensor& a, const at::Tensor& b) {
    const at::Tensor x = a.detach().contiguous(), y = b.detach().contiguous();
    return x.sizes() == y.sizes() && std::memcmp(x.data_ptr(), y.data_ptr(), x.nbytes()) == 0;
  };
  for (const at::ScalarType dtype : {at::kFloat, at::kDouble})
    for (const std::int64_t K : {1, 2, 4})
      for (const bool with_hessian : {true, false}) {
        INFO("dtype " << dtype << " K " << K << " input hessian " << with_hessian);
        const MlpJetLayers net = random_mlp({3, 16, 12, 2}, Activation::softplus, dtype);
        const InputJet in = random_input(9, 3, K, dtype);
        const Jet recorded = host_mlp_jet(in.jet(with_hessian), net);
        REQUIRE(recorded.value.requires_grad());
        Jet planned;
        {
          torch::NoGradGuard no_grad;
          planned = host_mlp_jet(in.jet(with_hessian), net);
        }
        CHECK_FALSE(planned.value.requires_grad());
        CHECK(planned.jacobian.is_contiguous());
        CHECK(same_bits(planned.value, recorded.value));
        CHECK(same_bits(planned.jacobian, recorded.jacobian));
        CHECK(same_bits(planned.hessian, recorded.hessian));
      }
}

TEST_CASE("the MLP jet on the host kernels in float32 agrees with the float64 reference", "[jets][host]") {
  at::manual_seed(12);
  const MlpJetLayers net64 = random_mlp({3, 64, 64, 1}, Activation::tanh, at::kDouble), net32 = to_float32(net64);
  const InputJet in = random_input(256, 3, 2, at::kDouble);
  const Jet j64 = reference_jet(in.jet(true), net64);
  const Jet in32{in.value.detach().to(at::kFloat), in.jacobian.detach().to(at::kFloat), in.jet(true).hessian.detach().to(at::kFloat)};
  const Jet j32 = host_mlp_jet(in32, net32);
  CHECK(relative(j32.value.to(at::kDouble), j64.value) <= 1e-5);
  CHECK(relative(j32.jacobian.to(at::kDouble), j64.jacobian) <= 1e-5);
  CHECK(relative(j32.hessian.to(at::kDouble), j64.hessian) <= 1e-4);
  // The parameters' gradients of the same functional, float32 host against float64 reference.
  const at::Tensor wh = at::randn({256, 1, 2, 2}, at::kDouble);
  const at::Tensor s64 = (j64.hessian * wh).sum(), s32 = (j32.hessian * wh.to(at::kFloat)).sum();
  const auto g64 = torch::autograd::grad({s64}, net64.weights), g32 = torch::autograd::grad({s32}, net32.weights);
  for (std::size_t l = 0; l < g64.size(); ++l) CHECK(relative(g32[l].to(at::kDouble), g64[l]) <= 1e-4);
}

TEST_CASE("the MLP jet's host kernels refuse what they do not serve", "[jets][host]") {
  const MlpJetLayers net = random_mlp({3, 8, 1}, Activation::tanh, at::kDouble);
  const InputJet in = random_input(4, 3, 2, at::kDouble);
  CHECK(host_mlp_jet_serves(in.jet(true), net));
  const Jet wrong_width = {in.value.narrow(1, 0, 2), in.jacobian.narrow(1, 0, 2), at::Tensor()};
  CHECK_FALSE(host_mlp_jet_serves(wrong_width, net));
  const Jet float32 = in.jet(true).to(at::kFloat);
  CHECK_FALSE(host_mlp_jet_serves(float32, net));  // parameters in float64
  CHECK_THROWS_WITH(host_mlp_jet(float32, net), Catch::Contains("does not serve"));
}

namespace {

// y = φ(MLP(s)) as plain ATen ops, for autograd to differentiate.
at::Tensor mlp_then_map(const at::Tensor& s, const MlpJetLayers& net, const MlpOutputMap& map) {
  at::Tensor h = s;
  for (std::size_t l = 0; l < net.weights.size(); ++l) {
    h = at::linear(h, net.weights[l], net.biases[l]);
    if (l + 1 == net.weights.size()) break;
    switch (net.activation) {
      case Activation::tanh: h = at::tanh(h); break;
      case Activation::relu: h = at::relu(h); break;
      case Activation::leaky_relu: h = at::leaky_relu(h, net.negative_slope); break;
      case Activation::softplus: h = at::softplus(h); break;
      case Activation::elu: h = at::elu(h); break;
    }
  }
  if (map.kind == MlpOutputMap::Kind::expected_input) return at::softmax(h, 1).matmul(at::tensor(map.forces, h.options())).unsqueeze(1);
  return at::max(at::min(h, at::tensor(map.high, h.options())), at::tensor(map.low, h.options()));
}

}  // namespace

TEST_CASE("the forward-over-reverse MLP Hessian on the host kernels equals autograd's (float64)", "[jets][host]") {
  at::manual_seed(13);
  for (const Activation activation : {Activation::tanh, Activation::softplus, Activation::elu, Activation::relu, Activation::leaky_relu}) {
    for (const std::int64_t K : {1, 3, 4, 6}) {
      for (const bool with_hessian : {true, false}) {
        for (const std::int64_t A : {1, 2, 3}) {
          for (const auto kind : {MlpOutputMap::Kind::clamp, MlpOutputMap::Kind::expected_input}) {
            const bool categorical = kind == MlpOutputMap::Kind::expected_input;
            if (categorical && A == 1) continue;
            INFO(config::name_of(activation) << " K " << K << " input hessian " << with_hessian << " outputs " << A
                                             << (categorical ? " expected input" : " clamp"));
            const MlpJetLayers net = random_mlp({5, 16, 12, A}, activation, at::kDouble);
            const InputJet in = random_input(48, 5, K, at::kDouble);
            MlpOutputMap map;
            map.kind = kind;
            if (categorical) {
              for (std::int64_t a = 0; a < A; ++a) map.forces.push_back(3.0 * static_cast<double>(a) - 2.0);
            }
            const Jet input = in.jet(with_hessian);
            if (!categorical) {  // bounds at the outputs' 20 % and 80 % quantiles: some rows clipped on either side
              const at::Tensor o = reference_jet(input, net).value.detach();
              for (std::int64_t a = 0; a < A; ++a) {
                map.low.push_back(o.select(1, a).quantile(0.2).item<double>());
                map.high.push_back(o.select(1, a).quantile(0.8).item<double>());
              }
            }
            const Jet reference = jet_by_autograd([&](const at::Tensor& s) { return mlp_then_map(s, net, map); }, input);
            if (!categorical) {
              const double clipped = (reference.jacobian.abs().sum(2) == 0).to(at::kDouble).mean().item<double>();
              INFO("clipped " << clipped);
              REQUIRE(clipped > 0.05);
              REQUIRE(clipped < 0.95);
            }
            REQUIRE(host_mlp_hessian_serves(input, net, map));
            {
              torch::NoGradGuard no_grad;  // the fit's and planning's: no tape
              const Jet host = host_mlp_hessian(input, net, map);
              CHECK(relative(host.value, reference.value) <= 1e-13);
              CHECK(relative(host.jacobian, reference.jacobian) <= 1e-12);
              CHECK(relative(host.hessian, reference.hessian_or_zeros()) <= 1e-11);
            }
            // Dreaming's: the same numbers, and the gradient of a functional of the output jet in
            // every weight, every bias and every part of the input jet.
            const Jet host = host_mlp_hessian(input, net, map);
            CHECK(relative(host.hessian, reference.hessian_or_zeros()) <= 1e-11);
            const Functional w = random_functional(host);
            const double g = relative(gradient(host, w, net, in, with_hessian), gradient(reference, w, net, in, with_hessian));
            INFO("gradient " << g);
            CHECK(g <= 1e-10);
          }
        }
      }
    }
  }
}

TEST_CASE("the forward-over-reverse MLP Hessian in float32 agrees with the float64 reference", "[jets][host]") {
  at::manual_seed(14);
  const MlpJetLayers net64 = random_mlp({6, 64, 64, 3}, Activation::tanh, at::kDouble), net32 = to_float32(net64);
  MlpOutputMap map{MlpOutputMap::Kind::expected_input, {}, {}, {-1.0, 0.0, 1.0}};
  const InputJet in = random_input(256, 6, 4, at::kDouble);
  const Jet reference = jet_by_autograd([&](const at::Tensor& s) { return mlp_then_map(s, net64, map); }, in.jet(true));
  torch::NoGradGuard no_grad;
  const Jet host = host_mlp_hessian(in.jet(true).to(at::kFloat), net32, map);
  CHECK(host.value.scalar_type() == at::kFloat);
  CHECK(relative(host.value.to(at::kDouble), reference.value) <= 1e-5);
  CHECK(relative(host.jacobian.to(at::kDouble), reference.jacobian) <= 1e-5);
  CHECK(relative(host.hessian.to(at::kDouble), reference.hessian) <= 1e-4);
}

TEST_CASE("the forward-over-reverse MLP Hessian refuses maps and inputs that do not fit", "[jets][host]") {
  const MlpJetLayers net = random_mlp({3, 8, 2}, Activation::tanh, at::kDouble);
  const InputJet in = random_input(4, 3, 2, at::kDouble);
  const MlpOutputMap map{MlpOutputMap::Kind::clamp, {-1.0, -1.0}, {1.0, 1.0}, {}};
  CHECK(host_mlp_hessian_serves(in.jet(true), net, map));
  CHECK_THROWS_WITH(host_mlp_hessian(in.jet(true), net, {MlpOutputMap::Kind::clamp, {-1.0}, {1.0}, {}}), Catch::Contains("does not serve"));
  CHECK_FALSE(host_mlp_hessian_serves(in.jet(true), net, {MlpOutputMap::Kind::clamp, {-1.0}, {1.0}, {}}));
  CHECK_FALSE(host_mlp_hessian_serves(in.jet(true), net, {MlpOutputMap::Kind::expected_input, {}, {}, {-1.0, 0.0, 1.0}}));
  CHECK_FALSE(host_mlp_hessian_serves(in.jet(true).to(at::kFloat), net, map));
}

TEST_CASE("the forward-over-reverse MLP Hessian's float32 gradient is as close to float64 as autograd's float32", "[jets][host]") {
  at::manual_seed(15);
  for (const auto kind : {MlpOutputMap::Kind::clamp, MlpOutputMap::Kind::expected_input}) {
    const bool categorical = kind == MlpOutputMap::Kind::expected_input;
    INFO((categorical ? "expected input" : "clamp"));
    // PPO's shapes: 4 observations, 64 × 64 tanh, 2 logits or 1 mean; steep, as a trained policy.
    MlpJetLayers net64 = random_mlp({4, 64, 64, categorical ? 2 : 1}, Activation::tanh, at::kDouble);
    {
      torch::NoGradGuard no_grad;
      net64.weights.back().mul_(4.0);
    }
    const MlpJetLayers net32 = to_float32(net64);
    const MlpOutputMap map = categorical ? MlpOutputMap{kind, {}, {}, {-10.0, 10.0}} : MlpOutputMap{kind, {-3.0}, {3.0}, {}};
    const InputJet in = random_input(256, 4, 4, at::kDouble);
    const InputJet in32{in.value.detach().to(at::kFloat).requires_grad_(true), in.jacobian.detach().to(at::kFloat).requires_grad_(true),
                        in.hessian.detach().to(at::kFloat).requires_grad_(true)};
    auto function = [&](const MlpJetLayers& net) { return [&, net](const at::Tensor& s) { return mlp_then_map(s, net, map); }; };
    const Jet reference = jet_by_autograd(function(net64), in.jet(true));
    const Functional w = random_functional(reference);
    const Functional w32{w.value.to(at::kFloat), w.jacobian.to(at::kFloat), w.hessian.to(at::kFloat)};
    const at::Tensor g64 = gradient(reference, w, net64, in, true);
    const at::Tensor g_host = gradient(host_mlp_hessian(in32.jet(true), net32, map), w32, net32, in32, true).to(at::kDouble);
    const at::Tensor g_autograd = gradient(jet_by_autograd(function(net32), in32.jet(true)), w32, net32, in32, true).to(at::kDouble);
    const double host_error = relative(g_host, g64), autograd_error = relative(g_autograd, g64);
    INFO("float32 gradient error: host " << host_error << ", autograd " << autograd_error);
    CHECK(host_error <= 1e-4);
    CHECK(host_error <= 10 * autograd_error + 1e-6);
  }
}
