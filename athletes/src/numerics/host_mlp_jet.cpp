#include "athletes/numerics/host_mlp_jet.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <stdexcept>

#include "athletes/numerics/host_layer_kernels.hpp"

namespace athletes {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;
using namespace elementwise;

// A jet's rows stacked slot-major, [S, B, W] with S = 1 + K + K(K + 1)/2: the values, then the
// tangents in each of the K directions, then the curvatures (k, l) for k <= l (row by row of the
// upper triangle: a Hessian is symmetric, and every layer keeps it so, so the lower triangle's
// rows would repeat the upper's — a third fewer rows at K = 4, a seventh at K = 2). A Linear layer
// is one product over all S·B rows (the bias only on the values'); each slot is a contiguous
// [B, W] block for the activation's passes.
constexpr std::int64_t kBlock = 1024;  // elements per slot a pass works on at a time

struct Slots {
  std::int64_t K, S, B;
  std::int64_t tangent(std::int64_t k) const { return 1 + k; }
  // k <= l: the upper triangle's rows before row k hold k K − k(k − 1)/2 slots.
  std::int64_t curvature(std::int64_t k, std::int64_t l) const { return 1 + K + k * K - k * (k - 1) / 2 + (l - k); }
};

constexpr std::int64_t slot_count(std::int64_t K) { return 1 + K + K * (K + 1) / 2; }

Slots slots_of(const at::Tensor& stacked) {
  const std::int64_t S = stacked.size(0);
  std::int64_t K = 0;
  while (slot_count(K) < S) ++K;
  if (slot_count(K) != S) throw std::logic_error("host_mlp_jet: a slot count that is not 1 + K + K(K + 1)/2");
  return {K, S, stacked.size(1)};
}

// What the forward pass keeps: the input slots, and per hidden layer the pre-activation slots,
// σ', σ'', σ''' [B, H] and σ's value [B, H]. A hidden layer's derivative slots are rebuilt from
// these in the backward (one pass) rather than kept: dreaming holds a tape per imagined step,
// and keeping them raised the default run's peak memory from 343 to 387-415 MB (four seeds).
struct Tape {
  at::Tensor input;
  std::vector<at::Tensor> pre, d1, d2, d3, values;
};

// A hidden layer's output slots from its pre-activation slots z: J' = σ' J and
// H'_kl = σ' H_kl + σ'' J_k J_l (the value slot, σ(z), is the caller's), in blocks that stay in
// the cache across slots.
template <class T>
void activate_derivative_slots(const Slots& s, std::int64_t n, const T* Z, const T* g1, const T* g2, T* A) {
  for (std::int64_t i0 = 0; i0 < n; i0 += kBlock) {
    const std::int64_t len = std::min(kBlock, n - i0);
    auto in = [&](std::int64_t slot) { return Z + slot * n + i0; };
    auto out = [&](std::int64_t slot) { return A + slot * n + i0; };
    for (std::int64_t k = 0; k < s.K; ++k) multiply(len, g1 + i0, in(s.tangent(k)), out(s.tangent(k)));
    for (std::int64_t k = 0; k < s.K; ++k)
      for (std::int64_t m = k; m < s.K; ++m)
        product_plus_triple(len, g1 + i0, in(s.curvature(k, m)), g2 + i0, in(s.tangent(k)), in(s.tangent(m)), out(s.curvature(k, m)));
  }
}

// Hidden layer l's output slots again, from the tape.
template <class T>
at::Tensor hidden_output(const Slots& s, const Tape& tape, std::size_t l) {
  const at::Tensor& z = tape.pre[l];
  at::Tensor a = at::empty_like(z);
  a.select(0, 0).copy_(tape.values[l]);
  activate_derivative_slots<T>(s, tape.d1[l].numel(), z.data_ptr<T>(), tape.d1[l].data_ptr<T>(), tape.d2[l].data_ptr<T>(),
                               a.data_ptr<T>());
  return a;
}

template <class T>
at::Tensor forward_pass(const at::Tensor& stacked, const MlpJetLayers& net, Tape& tape) {
  const Slots s = slots_of(stacked);
  const std::int64_t rows = s.S * s.B;
  const std::size_t L = net.weights.size();
  tape.input = stacked;
  at::Tensor x = stacked;
  for (std::size_t l = 0; l < L; ++l) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t out = W.size(0), in = W.size(1);
    at::Tensor z = at::empty({s.S, s.B, out}, x.options());
    row_major_gemm<T>(false, true, rows, out, in, x.data_ptr<T>(), W.data_ptr<T>(), false, z.data_ptr<T>());
    if (l + 1 == L) {  // no activation after the last layer
      z.select(0, 0).add_(net.biases[l]);
      return z;
    }
    const std::int64_t n = s.B * out;
    at::Tensor a = at::empty_like(z), d1 = at::empty({s.B, out}, x.options()), d2 = at::empty_like(d1), d3 = at::empty_like(d1);
    T* A = a.data_ptr<T>();
    const T* Z = z.data_ptr<T>();
    std::copy(Z, Z + n, A);
    activation_derivatives<T>(net.activation, net.negative_slope, net.biases[l].data_ptr<T>(), s.B, out, true, A,
                              d1.data_ptr<T>(), d2.data_ptr<T>(), d3.data_ptr<T>());
    activate_derivative_slots<T>(s, n, Z, d1.data_ptr<T>(), d2.data_ptr<T>(), A);
    tape.pre.push_back(z);
    tape.d1.push_back(d1);
    tape.d2.push_back(d2);
    tape.d3.push_back(d3);
    tape.values.push_back(a.select(0, 0).clone());
    x = a;
  }
  throw std::logic_error("host_mlp_jet: a network without layers");
}

// The activation's pass in reverse: the output slots' adjoints ā (value), J̄, H̄ give the
// pre-activation's
//   z̄ = σ' ā + σ'' Σ_k J̄_k J_k + Σ_kl H̄_kl (σ'' H_kl + σ''' J_k J_l)
//   J̄z_k = σ' J̄_k + σ'' Σ_l (H̄_kl + H̄_lk) J_l,   H̄z_kl = σ' H̄_kl.
template <class T>
at::Tensor activation_backward(const Slots& s, const at::Tensor& a_bar, const at::Tensor& pre, const at::Tensor& d1,
                               const at::Tensor& d2, const at::Tensor& d3) {
  const std::int64_t n = d1.numel();
  at::Tensor z_bar = at::empty_like(a_bar);
  const T *Ab = a_bar.data_ptr<T>(), *Z = pre.data_ptr<T>(), *G1 = d1.data_ptr<T>(), *G2 = d2.data_ptr<T>(), *G3 = d3.data_ptr<T>();
  T* Zb = z_bar.data_ptr<T>();
  std::vector<T> weight(static_cast<std::size_t>(kBlock));
  for (std::int64_t i0 = 0; i0 < n; i0 += kBlock) {
    const std::int64_t len = std::min(kBlock, n - i0);
    const T *g1 = G1 + i0, *g2 = G2 + i0, *g3 = G3 + i0;
    auto in = [&](const T* base, std::int64_t slot) { return base + slot * n + i0; };
    auto out = [&](std::int64_t slot) { return Zb + slot * n + i0; };
    multiply(len, g1, in(Ab, 0), out(0));
    for (std::int64_t k = 0; k < s.K; ++k) {
      add_triple(len, g2, in(Ab, s.tangent(k)), in(Z, s.tangent(k)), out(0));
      multiply(len, g1, in(Ab, s.tangent(k)), out(s.tangent(k)));
    }
    for (std::int64_t k = 0; k < s.K; ++k)
      for (std::int64_t m = k; m < s.K; ++m) {  // a slot stands for (k, m) and (m, k): ā is their sum
        const T* abkm = in(Ab, s.curvature(k, m));
        // z̄ += ā_kl (σ'' H_kl + σ''' J_k J_l)
        add_curvature_term(len, abkm, g2, in(Z, s.curvature(k, m)), g3, in(Z, s.tangent(k)), in(Z, s.tangent(m)), out(0));
        multiply(len, g2, abkm, weight.data());
        add_product(len, weight.data(), in(Z, s.tangent(m)), out(s.tangent(k)));
        add_product(len, weight.data(), in(Z, s.tangent(k)), out(s.tangent(m)));  // k = m: the square's, twice
        multiply(len, g1, abkm, out(s.curvature(k, m)));
      }
  }
  return z_bar;
}

// From the output slots' adjoint: the parameters' gradients and the input slots' adjoint.
template <class T>
at::Tensor backward_pass(const at::Tensor& output_bar, const MlpJetLayers& net, const Tape& tape, std::vector<at::Tensor>& grad_W,
                         std::vector<at::Tensor>& grad_b) {
  const Slots s = slots_of(output_bar);
  const std::int64_t rows = s.S * s.B;
  const std::size_t L = net.weights.size();
  grad_W.assign(L, at::Tensor());
  grad_b.assign(L, at::Tensor());
  at::Tensor g = output_bar;  // the adjoint of layer l's output before its activation
  for (std::size_t l = L; l-- > 0;) {
    const at::Tensor& W = net.weights[l];
    const at::Tensor x = l == 0 ? tape.input : hidden_output<T>(s, tape, l - 1);
    const std::int64_t out = W.size(0), in = W.size(1);
    grad_W[l] = at::empty_like(W);
    row_major_gemm<T>(true, false, out, in, rows, g.data_ptr<T>(), x.data_ptr<T>(), false, grad_W[l].data_ptr<T>());
    grad_b[l] = g.select(0, 0).sum(0);
    at::Tensor x_bar = at::empty_like(x);
    row_major_gemm<T>(false, false, rows, in, out, g.data_ptr<T>(), W.data_ptr<T>(), false, x_bar.data_ptr<T>());
    if (l == 0) return x_bar;
    g = activation_backward<T>(s, x_bar, tape.pre[l - 1], tape.d1[l - 1], tape.d2[l - 1], tape.d3[l - 1]);
  }
  throw std::logic_error("host_mlp_jet: a network without layers");
}

MlpJetLayers layers_of(const variable_list& weights, const variable_list& biases, std::int64_t activation, double slope) {
  return {weights, biases, static_cast<Activation>(activation), slope};
}

struct HostMlpJet : torch::autograd::Function<HostMlpJet> {
  // TensorLists, not vectors: autograd counts each of their tensors as an input with a gradient.
  static at::Tensor forward(AutogradContext* ctx, at::Tensor stacked, at::TensorList weight_list, at::TensorList bias_list,
                            std::int64_t activation, double slope) {
    const variable_list weights = weight_list.vec(), biases = bias_list.vec();
    const MlpJetLayers net = layers_of(weights, biases, activation, slope);
    Tape tape;
    const at::Tensor out = stacked.scalar_type() == at::kDouble ? forward_pass<double>(stacked, net, tape)
                                                                : forward_pass<float>(stacked, net, tape);
    ctx->saved_data["activation"] = activation;
    ctx->saved_data["slope"] = slope;
    ctx->saved_data["layers"] = static_cast<std::int64_t>(weights.size());
    // The tape is made here (no graph of its own); the parameters are saved as inputs.
    ctx->saved_data["input"] = tape.input;
    ctx->saved_data["values"] = tape.values;
    ctx->saved_data["pre"] = tape.pre;
    ctx->saved_data["d1"] = tape.d1;
    ctx->saved_data["d2"] = tape.d2;
    ctx->saved_data["d3"] = tape.d3;
    variable_list saved = weights;
    saved.insert(saved.end(), biases.begin(), biases.end());
    ctx->save_for_backward(saved);
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const auto L = static_cast<std::ptrdiff_t>(ctx->saved_data["layers"].toInt());
    const MlpJetLayers net = layers_of(variable_list(saved.begin(), saved.begin() + L), variable_list(saved.begin() + L, saved.end()),
                                       ctx->saved_data["activation"].toInt(), ctx->saved_data["slope"].to<double>());
    Tape tape;
    tape.input = ctx->saved_data["input"].toTensor();
    tape.values = ctx->saved_data["values"].toTensorVector();
    tape.pre = ctx->saved_data["pre"].toTensorVector();
    tape.d1 = ctx->saved_data["d1"].toTensorVector();
    tape.d2 = ctx->saved_data["d2"].toTensorVector();
    tape.d3 = ctx->saved_data["d3"].toTensorVector();
    const at::Tensor g = grad_outputs[0].contiguous();
    std::vector<at::Tensor> grad_W, grad_b;
    const at::Tensor input_bar = g.scalar_type() == at::kDouble ? backward_pass<double>(g, net, tape, grad_W, grad_b)
                                                                : backward_pass<float>(g, net, tape, grad_W, grad_b);
    // One per forward argument: the stacked input, each weight, each bias, activation, slope.
    variable_list grads{input_bar};
    grads.insert(grads.end(), grad_W.begin(), grad_W.end());
    grads.insert(grads.end(), grad_b.begin(), grad_b.end());
    grads.resize(grads.size() + 2);
    return grads;
  }
};

// The rows of a K × K matrix's upper triangle in slot order, and for each of its K² entries the
// triangle's row that holds it (both as index tensors: autograd sums what the entries share).
at::Tensor upper_triangle_rows(std::int64_t K) {
  std::vector<std::int64_t> rows;
  for (std::int64_t k = 0; k < K; ++k)
    for (std::int64_t l = k; l < K; ++l) rows.push_back(k * K + l);
  return at::tensor(rows, at::kLong);
}

at::Tensor symmetric_entries(std::int64_t K) {
  std::vector<std::int64_t> slot(K * K);
  const Slots s{K, slot_count(K), 0};
  for (std::int64_t k = 0; k < K; ++k)
    for (std::int64_t l = 0; l < K; ++l) slot[k * K + l] = s.curvature(std::min(k, l), std::max(k, l)) - (1 + K);
  return at::tensor(slot, at::kLong);
}

// The input's Hessian is symmetric (a jet's): its upper triangle is all the slots take, and its
// adjoint goes there (the sum of both entries', which is what a symmetric input's derivative is).
at::Tensor stack_slots(const Jet& x) {
  const std::int64_t B = x.value.size(0), I = x.width(), K = x.inputs();
  const at::Tensor curvatures = x.hessian.defined()
                                    ? x.hessian.permute({2, 3, 0, 1}).reshape({K * K, B, I}).index_select(0, upper_triangle_rows(K))
                                    : at::zeros({K * (K + 1) / 2, B, I}, x.value.options());
  return at::cat({x.value.unsqueeze(0), x.jacobian.permute({2, 0, 1}), curvatures}, 0).contiguous();
}

Jet unstack_slots(const at::Tensor& y, std::int64_t K) {
  const std::int64_t B = y.size(1), U = y.size(2);
  const at::Tensor hessian = y.narrow(0, 1 + K, K * (K + 1) / 2).index_select(0, symmetric_entries(K)).reshape({K, K, B, U});
  return {y.select(0, 0), y.narrow(0, 1, K).permute({1, 2, 0}), hessian.permute({2, 3, 0, 1})};
}

// stack_slots and unstack_slots as loops over host memory, for the forward pass without grad
// mode (planning's 32 rows a step, where their dozen small ATen operators cost more than the
// copies); the outputs are contiguous, as the jet's consumers take them.
template <class T>
at::Tensor stack_slots_on_host(const Jet& x) {
  const std::int64_t B = x.value.size(0), I = x.width(), K = x.inputs();
  const Slots s{K, slot_count(K), B};
  const at::Tensor v = x.value.contiguous(), J = x.jacobian.contiguous();
  const at::Tensor H = x.hessian.defined() ? x.hessian.contiguous() : at::Tensor();
  at::Tensor stacked = at::empty({s.S, B, I}, x.value.options());
  const T *pv = v.data_ptr<T>(), *pJ = J.data_ptr<T>(), *pH = H.defined() ? H.data_ptr<T>() : nullptr;
  T* out = stacked.data_ptr<T>();
  auto slot = [&](std::int64_t index) { return out + index * B * I; };
  std::copy(pv, pv + B * I, slot(0));
  for (std::int64_t e = 0; e < B * I; ++e)
    for (std::int64_t k = 0; k < K; ++k) {
      slot(s.tangent(k))[e] = pJ[e * K + k];
      for (std::int64_t l = k; l < K; ++l) slot(s.curvature(k, l))[e] = pH ? pH[(e * K + k) * K + l] : T(0);
    }
  return stacked;
}

template <class T>
Jet unstack_slots_on_host(const at::Tensor& y, std::int64_t K) {
  const std::int64_t B = y.size(1), U = y.size(2);
  const Slots s{K, slot_count(K), B};
  Jet out{at::empty({B, U}, y.options()), at::empty({B, U, K}, y.options()), at::empty({B, U, K, K}, y.options())};
  const T* in = y.data_ptr<T>();
  auto slot = [&](std::int64_t index) { return in + index * B * U; };
  T *v = out.value.data_ptr<T>(), *J = out.jacobian.data_ptr<T>(), *H = out.hessian.data_ptr<T>();
  std::copy(slot(0), slot(0) + B * U, v);
  for (std::int64_t e = 0; e < B * U; ++e)
    for (std::int64_t k = 0; k < K; ++k) {
      J[e * K + k] = slot(s.tangent(k))[e];
      for (std::int64_t l = 0; l < K; ++l) H[(e * K + k) * K + l] = slot(s.curvature(std::min(k, l), std::max(k, l)))[e];
    }
  return out;
}

template <class T>
Jet forward_without_graph(const Jet& input, const MlpJetLayers& layers) {
  Tape tape;
  return unstack_slots_on_host<T>(forward_pass<T>(stack_slots_on_host<T>(input), layers, tape), input.inputs());
}

}  // namespace

bool host_mlp_jet_serves(const Jet& input, const MlpJetLayers& layers) {
  const auto dtype = input.value.scalar_type();
  if (!input.value.device().is_cpu() || (dtype != at::kFloat && dtype != at::kDouble)) return false;
  if (layers.weights.empty() || layers.weights.size() != layers.biases.size()) return false;
  std::int64_t width = input.width();
  for (std::size_t l = 0; l < layers.weights.size(); ++l) {
    const at::Tensor &W = layers.weights[l], &b = layers.biases[l];
    if (!b.defined() || !W.device().is_cpu() || W.scalar_type() != dtype || b.scalar_type() != dtype) return false;
    if (W.dim() != 2 || W.size(1) != width || b.numel() != W.size(0) || !W.is_contiguous() || !b.is_contiguous()) return false;
    width = W.size(0);
  }
  return true;
}

Jet host_mlp_jet(const Jet& input, const MlpJetLayers& layers) {
  if (!host_mlp_jet_serves(input, layers)) throw std::invalid_argument("host_mlp_jet: inputs it does not serve (host_mlp_jet_serves)");
  // Planning's imagined steps: the same forward pass without the autograd function's bookkeeping.
  if (!at::GradMode::is_enabled())
    return input.value.scalar_type() == at::kDouble ? forward_without_graph<double>(input, layers) : forward_without_graph<float>(input, layers);
  const at::Tensor out = HostMlpJet::apply(stack_slots(input), at::TensorList(layers.weights), at::TensorList(layers.biases),
                                           static_cast<std::int64_t>(layers.activation), layers.negative_slope);
  return unstack_slots(out, input.inputs());
}

}  // namespace athletes
