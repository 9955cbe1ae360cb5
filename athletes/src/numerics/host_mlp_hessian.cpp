#include "athletes/numerics/host_mlp_hessian.hpp"

#include <torch/torch.h>

#include <stdexcept>

#include "athletes/numerics/host_layer_kernels.hpp"
#include "host_mlp_hessian_tape.hpp"

namespace athletes {
namespace host_mlp_hessian_detail {
namespace {

using namespace elementwise;

template <class T>
Forward forward(const at::Tensor& stacked, const MlpJetLayers& net) {
  Forward f;
  const std::int64_t S = stacked.size(0), B = stacked.size(1), rows = S * B;
  const std::size_t L = net.weights.size();
  at::Tensor x = stacked;
  for (std::size_t l = 0; l < L; ++l) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t out = W.size(0), in = W.size(1);
    f.inputs.push_back(x);
    at::Tensor z = at::empty({S, B, out}, x.options());
    row_major_gemm<T>(false, true, rows, out, in, x.data_ptr<T>(), W.data_ptr<T>(), false, z.data_ptr<T>());
    if (l + 1 == L) {  // no activation after the last layer
      z.select(0, 0).add_(net.biases[l]);
      f.output = z;
      return f;
    }
    const std::int64_t n = B * out;
    at::Tensor a = at::empty_like(z), d1 = at::empty({B, out}, x.options()), d2 = at::empty_like(d1), d3 = at::empty_like(d1);
    T* A = a.data_ptr<T>();
    const T* Z = z.data_ptr<T>();
    std::copy(Z, Z + n, A);
    activation_derivatives<T>(net.activation, net.negative_slope, net.biases[l].data_ptr<T>(), B, out, true, A, d1.data_ptr<T>(),
                              d2.data_ptr<T>(), d3.data_ptr<T>());
    for (std::int64_t k = 1; k < S; ++k) multiply(n, d1.data_ptr<T>(), Z + k * n, A + k * n);
    f.pre.push_back(z);
    f.d1.push_back(d1);
    f.d2.push_back(d2);
    f.d3.push_back(d3);
    x = a;
  }
  throw std::logic_error("host_mlp_hessian: a network without layers");
}

// The reverse pass of one output from its adjoint slots G [1 + K, B, A].
template <class T>
Reverse reverse(const at::Tensor& G, const MlpJetLayers& net, const Forward& f) {
  const std::size_t L = net.weights.size();
  const std::int64_t S = G.size(0), B = G.size(1), rows = S * B;
  Reverse r{std::vector<at::Tensor>(L), std::vector<at::Tensor>(L)};
  r.delta[L - 1] = G;
  for (std::size_t l = L; l-- > 0;) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t out = W.size(0), in = W.size(1);
    at::Tensor g = at::empty({S, B, in}, G.options());
    row_major_gemm<T>(false, false, rows, in, out, r.delta[l].data_ptr<T>(), W.data_ptr<T>(), false, g.data_ptr<T>());
    r.adjoint[l] = g;
    if (l == 0) break;
    const std::int64_t n = B * in;
    const T *g1 = f.d1[l - 1].data_ptr<T>(), *g2 = f.d2[l - 1].data_ptr<T>(), *tangents = f.pre[l - 1].data_ptr<T>(),
            *adjoint = g.data_ptr<T>();
    at::Tensor delta = at::empty_like(g);
    T* D = delta.data_ptr<T>();
    multiply(n, g1, adjoint, D);
    for (std::int64_t k = 1; k < S; ++k) product_plus_triple(n, g1, adjoint + k * n, g2, tangents + k * n, adjoint, D + k * n);
    r.delta[l - 1] = delta;
  }
  return r;
}

}  // namespace

template <class T>
Evaluation evaluate(const at::Tensor& stacked, const at::Tensor& input_hessian, const MlpJetLayers& net, const MlpOutputMap& map) {
  const std::int64_t S = stacked.size(0), K = S - 1, B = stacked.size(1), I = stacked.size(2);
  const at::Tensor J = stacked.narrow(0, 1, K).permute({1, 2, 0});  // [B, I, K]
  Evaluation e{{}, forward<T>(stacked, net), {}};
  const std::int64_t A = e.f.output.size(2), U = map.kind == MlpOutputMap::Kind::clamp ? A : 1, slot = B * A;
  const auto options = stacked.options();
  e.y = {at::empty({B, U}, options), at::empty({B, U, K}, options), at::empty({B, U, K, K}, options)};
  const T* O = e.f.output.data_ptr<T>();
  T* value = e.y.value.data_ptr<T>();
  std::vector<T> grad(static_cast<std::size_t>(A)), hess(static_cast<std::size_t>(A * A));
  for (std::int64_t u = 0; u < U; ++u) {
    at::Tensor seeds = at::empty({S, B, A}, options);
    T* G = seeds.data_ptr<T>();
    for (std::int64_t b = 0; b < B; ++b) {
      value[b * U + u] = output_map<T>(map, O + b * A, A, u, grad.data(), hess.data(), nullptr);
      for (std::int64_t a = 0; a < A; ++a) G[b * A + a] = grad[a];
      for (std::int64_t k = 1; k < S; ++k)
        for (std::int64_t a = 0; a < A; ++a) {
          T s = 0;
          for (std::int64_t c = 0; c < A; ++c) s += hess[a * A + c] * O[k * slot + b * A + c];
          G[k * slot + b * A + a] = s;
        }
    }
    e.reverses.push_back(reverse<T>(seeds, net, e.f));
    const at::Tensor& g = e.reverses.back().adjoint[0];
    const at::Tensor g0 = g.select(0, 0).unsqueeze(1);  // [B, 1, I]
    e.y.jacobian.select(1, u).copy_(at::bmm(g0, J).squeeze(1));
    at::Tensor h = at::bmm(g.narrow(0, 1, K).permute({1, 0, 2}), J);  // [B, K, K]
    if (input_hessian.defined()) h += at::bmm(g0, input_hessian.reshape({B, I, K * K})).view({B, K, K});
    e.y.hessian.select(1, u).copy_(h);
  }
  return e;
}

template Evaluation evaluate<float>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&);
template Evaluation evaluate<double>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&);

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// The evaluation as an autograd function of the input jet and the parameters. The backward
// evaluates again rather than keeping the tape: dreaming holds one call per imagined step and
// stage, and keeping the tapes raised lbpo/acrobot's peak from 1.9 to 2.4 GB.
struct HostMlpHessian : torch::autograd::Function<HostMlpHessian> {
  static variable_list forward(AutogradContext* ctx, at::Tensor stacked, at::Tensor input_hessian, at::TensorList weight_list,
                               at::TensorList bias_list, std::int64_t activation, double slope, const MlpOutputMap& map) {
    const MlpJetLayers net{weight_list.vec(), bias_list.vec(), static_cast<Activation>(activation), slope};
    const at::Tensor hessian = input_hessian.numel() ? input_hessian : at::Tensor();
    const Evaluation e = stacked.scalar_type() == at::kDouble ? evaluate<double>(stacked, hessian, net, map)
                                                              : evaluate<float>(stacked, hessian, net, map);
    ctx->saved_data["activation"] = activation;
    ctx->saved_data["slope"] = slope;
    ctx->saved_data["kind"] = static_cast<std::int64_t>(map.kind);
    ctx->saved_data["low"] = at::tensor(map.low, at::kDouble);
    ctx->saved_data["high"] = at::tensor(map.high, at::kDouble);
    ctx->saved_data["forces"] = at::tensor(map.forces, at::kDouble);
    ctx->saved_data["layers"] = static_cast<std::int64_t>(net.weights.size());
    variable_list saved{stacked, input_hessian};
    saved.insert(saved.end(), net.weights.begin(), net.weights.end());
    saved.insert(saved.end(), net.biases.begin(), net.biases.end());
    ctx->save_for_backward(saved);
    return {e.y.value, e.y.jacobian, e.y.hessian};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const auto L = static_cast<std::ptrdiff_t>(ctx->saved_data["layers"].toInt());
    const MlpJetLayers net{variable_list(saved.begin() + 2, saved.begin() + 2 + L), variable_list(saved.begin() + 2 + L, saved.end()),
                           static_cast<Activation>(ctx->saved_data["activation"].toInt()), ctx->saved_data["slope"].to<double>()};
    auto numbers = [&](const char* key) {
      const at::Tensor t = ctx->saved_data[key].toTensor();
      return std::vector<double>(t.data_ptr<double>(), t.data_ptr<double>() + t.numel());
    };
    const MlpOutputMap map{static_cast<MlpOutputMap::Kind>(ctx->saved_data["kind"].toInt()), numbers("low"), numbers("high"),
                           numbers("forces")};
    const at::Tensor& stacked = saved[0];
    const at::Tensor hessian = saved[1].numel() ? saved[1] : at::Tensor();
    auto run = [&](auto zero) {
      using T = decltype(zero);
      const Evaluation e = evaluate<T>(stacked, hessian, net, map);
      auto bar = [&](std::size_t i, const at::Tensor& like) {
        return grad_outputs[i].defined() ? grad_outputs[i].contiguous() : at::zeros_like(like);
      };
      return host_mlp_hessian_detail::backward<T>(stacked, hessian, net, map, e, bar(0, e.y.value), bar(1, e.y.jacobian),
                                                  bar(2, e.y.hessian));
    };
    const Adjoints a = stacked.scalar_type() == at::kDouble ? run(0.0) : run(0.0f);
    // One per forward argument: the stacked jet, the input Hessian, each weight, each bias, then
    // the activation, the slope and the map.
    variable_list grads{a.stacked, a.input_hessian};
    grads.insert(grads.end(), a.weights.begin(), a.weights.end());
    grads.insert(grads.end(), a.biases.begin(), a.biases.end());
    grads.resize(grads.size() + 3);
    return grads;
  }
};

at::Tensor stack_slots(const Jet& x) { return at::cat({x.value.unsqueeze(0), x.jacobian.permute({2, 0, 1})}, 0).contiguous(); }

}  // namespace
}  // namespace host_mlp_hessian_detail

using namespace host_mlp_hessian_detail;

bool host_mlp_hessian_serves(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map) {
  if (!host_mlp_jet_serves(input, layers)) return false;
  const auto dtype = input.value.scalar_type();
  if (input.jacobian.scalar_type() != dtype || !input.jacobian.device().is_cpu()) return false;
  if (input.hessian.defined() && (input.hessian.scalar_type() != dtype || !input.hessian.device().is_cpu())) return false;
  const auto A = static_cast<std::size_t>(layers.weights.back().size(0));
  if (map.kind == MlpOutputMap::Kind::clamp) return map.low.size() == A && map.high.size() == A;
  return map.forces.size() == A;
}

Jet host_mlp_hessian(const Jet& input, const MlpJetLayers& layers, const MlpOutputMap& map) {
  if (!host_mlp_hessian_serves(input, layers, map))
    throw std::invalid_argument("host_mlp_hessian: inputs it does not serve (host_mlp_hessian_serves)");
  const at::Tensor stacked = stack_slots(input);
  const at::Tensor hessian = input.hessian.defined() ? input.hessian.contiguous() : at::Tensor();
  if (!at::GradMode::is_enabled())  // no tape, no graph
    return (stacked.scalar_type() == at::kDouble ? evaluate<double>(stacked, hessian, layers, map)
                                                 : evaluate<float>(stacked, hessian, layers, map)).y;
  const variable_list y = HostMlpHessian::apply(stacked, hessian.defined() ? hessian : at::empty({0}, stacked.options()),
                                                at::TensorList(layers.weights), at::TensorList(layers.biases),
                                                static_cast<std::int64_t>(layers.activation), layers.negative_slope, map);
  return {y[0], y[1], y[2]};
}

}  // namespace athletes
