// The reverse of host_mlp_hessian's evaluation (host_mlp_hessian_tape.hpp has the formulas it
// reverses): (1) the assembly of J_y and H_y, (2) each output's reverse pass bottom-up, with the
// output map's third derivatives entering through its seeds, (3) the forward pass top-down.
#include <ATen/ATen.h>

#include "athletes/numerics/host_layer_kernels.hpp"
#include "host_mlp_hessian_tape.hpp"

namespace athletes::host_mlp_hessian_detail {
namespace {

// The elementwise passes, each over n units and S slots of distinct arrays (restrict: they
// vectorise without runtime alias checks).
//
// The reverse pass's activation, δ⁰ = σ' g⁰ and δ_k = σ' g_k + σ'' ż_k g⁰, in reverse: from δ̄ to
// ḡ (`g_bar`), accumulated into σ̄', σ̄'' and the tangents' ż̄.
template <class T>
void activation_pass_backward(std::int64_t n, std::int64_t S, const T* __restrict delta_bar, const T* __restrict g,
                              const T* __restrict z, const T* __restrict g1, const T* __restrict g2, T* __restrict g_bar,
                              T* __restrict d1_bar, T* __restrict d2_bar, T* __restrict z_bar) {
  for (std::int64_t i = 0; i < n; ++i) {
    g_bar[i] = g1[i] * delta_bar[i];
    d1_bar[i] += delta_bar[i] * g[i];
  }
  for (std::int64_t k = 1; k < S; ++k) {
    const std::int64_t o = k * n;
    for (std::int64_t i = 0; i < n; ++i) {
      const T d = delta_bar[o + i];
      g_bar[i] += g2[i] * z[o + i] * d;
      g_bar[o + i] = g1[i] * d;
      d1_bar[i] += d * g[o + i];
      d2_bar[i] += d * z[o + i] * g[i];
      z_bar[o + i] += d * g2[i] * g[i];
    }
  }
}

// The forward pass's activation, x⁰ = σ(z⁰) and x_k = σ' ż_k, in reverse:
// z̄_k = σ' x̄_k + ż̄_k, z̄⁰ = σ' x̄⁰ + Σ_k σ'' ż_k x̄_k + σ'' σ̄' + σ''' σ̄''.
template <class T>
void layer_pass_backward(std::int64_t n, std::int64_t S, const T* __restrict x_bar, const T* __restrict z, const T* __restrict g1,
                         const T* __restrict g2, const T* __restrict g3, const T* __restrict d1_bar, const T* __restrict d2_bar,
                         const T* __restrict tangents_bar, T* __restrict z_bar) {
  for (std::int64_t i = 0; i < n; ++i) z_bar[i] = g1[i] * x_bar[i] + g2[i] * d1_bar[i] + g3[i] * d2_bar[i];
  for (std::int64_t k = 1; k < S; ++k) {
    const std::int64_t o = k * n;
    for (std::int64_t i = 0; i < n; ++i) {
      z_bar[i] += g2[i] * z[o + i] * x_bar[o + i];
      z_bar[o + i] = g1[i] * x_bar[o + i] + tangents_bar[o + i];
    }
  }
}

}  // namespace

template <class T>
Adjoints backward(const at::Tensor& stacked, const at::Tensor& input_hessian, const MlpJetLayers& net, const MlpOutputMap& map,
                  const Evaluation& e, const at::Tensor& value_bar, const at::Tensor& jacobian_bar, const at::Tensor& hessian_bar) {
  const std::int64_t S = stacked.size(0), K = S - 1, B = stacked.size(1), I = stacked.size(2), rows = S * B;
  const std::size_t L = net.weights.size();
  const std::int64_t A = e.f.output.size(2), U = value_bar.size(1), slot = B * A;
  const at::Tensor J = stacked.narrow(0, 1, K).permute({1, 2, 0});  // [B, I, K]
  Adjoints out{at::zeros_like(stacked), input_hessian.defined() ? at::zeros_like(input_hessian) : at::Tensor(), {}, {}};
  for (std::size_t l = 0; l < L; ++l) {
    out.weights.push_back(at::zeros_like(net.weights[l]));
    out.biases.push_back(at::zeros_like(net.biases[l]));
  }
  // What the reverse passes read from the forward pass, whose adjoints they accumulate: σ', σ''
  // and the pre-activation tangents per hidden layer, and the output slots.
  std::vector<at::Tensor> d1_bar, d2_bar, pre_bar;
  for (std::size_t l = 0; l + 1 < L; ++l) {
    d1_bar.push_back(at::zeros_like(e.f.d1[l]));
    d2_bar.push_back(at::zeros_like(e.f.d2[l]));
    pre_bar.push_back(at::zeros_like(e.f.pre[l]));
  }
  at::Tensor output_bar = at::zeros_like(e.f.output);
  T* Ob = output_bar.data_ptr<T>();
  const T* O = e.f.output.data_ptr<T>();
  const T* yb = value_bar.data_ptr<T>();
  std::vector<T> grad(static_cast<std::size_t>(A)), hess(static_cast<std::size_t>(A * A)), third(static_cast<std::size_t>(A * A * A));
  for (std::int64_t u = 0; u < U; ++u) {
    const Reverse& r = e.reverses[static_cast<std::size_t>(u)];
    // (1) J_y = g⁰ᵀ J and H_y = Σ_d ġ_k,d J_d,j + Σ_d g⁰_d H_s[d], from g = the input's adjoint slots.
    const at::Tensor g0 = r.adjoint[0].select(0, 0), gk = r.adjoint[0].narrow(0, 1, K);  // [B, I], [K, B, I]
    const at::Tensor Jb = jacobian_bar.select(1, u), Hb = hessian_bar.select(1, u);     // [B, K], [B, K, K]
    at::Tensor g_bar = at::empty({S, B, I}, stacked.options());
    at::Tensor value_part = at::bmm(J, Jb.unsqueeze(2)).squeeze(2);
    if (input_hessian.defined()) value_part += at::bmm(input_hessian.reshape({B, I, K * K}), Hb.reshape({B, K * K, 1})).squeeze(2);
    g_bar.select(0, 0).copy_(value_part);
    g_bar.narrow(0, 1, K).copy_(at::bmm(Hb, J.transpose(1, 2)).permute({1, 0, 2}));
    const at::Tensor J_bar = at::bmm(g0.unsqueeze(2), Jb.unsqueeze(1)) + at::bmm(gk.permute({1, 2, 0}), Hb);  // [B, I, K]
    out.stacked.narrow(0, 1, K).add_(J_bar.permute({2, 0, 1}));
    if (input_hessian.defined()) out.input_hessian.add_((g0.unsqueeze(2) * Hb.reshape({B, 1, K * K})).view({B, I, K, K}));
    // (2) The reverse pass, bottom-up: g_l = δ_l W_l.
    for (std::size_t l = 0; l < L; ++l) {
      const at::Tensor& W = net.weights[l];
      const std::int64_t o = W.size(0), in = W.size(1), n = B * o;
      row_major_gemm<T>(true, false, o, in, rows, r.delta[l].data_ptr<T>(), g_bar.data_ptr<T>(), true, out.weights[l].data_ptr<T>());
      at::Tensor delta_bar = at::empty({S, B, o}, stacked.options());
      row_major_gemm<T>(false, true, rows, o, in, g_bar.data_ptr<T>(), W.data_ptr<T>(), false, delta_bar.data_ptr<T>());
      const T* Db = delta_bar.data_ptr<T>();
      if (l + 1 < L) {  // δ⁰ = σ' g⁰, δ_k = σ' g_k + σ'' ż_k g⁰, g the adjoint of layer l + 1's input
        at::Tensor next = at::empty_like(delta_bar);
        activation_pass_backward<T>(n, S, Db, r.adjoint[l + 1].data_ptr<T>(), e.f.pre[l].data_ptr<T>(), e.f.d1[l].data_ptr<T>(),
                                    e.f.d2[l].data_ptr<T>(), next.data_ptr<T>(), d1_bar[l].data_ptr<T>(), d2_bar[l].data_ptr<T>(),
                                    pre_bar[l].data_ptr<T>());
        g_bar = next;
        continue;
      }
      // The seeds δ⁰ = ∇φ_u(o) and δ_k = ∇²φ_u ȯ_k, and the value y_u = φ_u(o): to o and ȯ.
      for (std::int64_t b = 0; b < B; ++b) {
        output_map<T>(map, O + b * A, A, u, grad.data(), hess.data(), third.data());
        for (std::int64_t a = 0; a < A; ++a) {
          T sum = yb[b * U + u] * grad[a];
          for (std::int64_t c = 0; c < A; ++c) sum += hess[a * A + c] * Db[b * A + c];
          for (std::int64_t k = 1; k < S; ++k)
            for (std::int64_t c = 0; c < A; ++c) {
              const T dk = Db[k * slot + b * A + c];
              Ob[k * slot + b * A + a] += hess[a * A + c] * dk;
              for (std::int64_t d = 0; d < A; ++d) sum += dk * O[k * slot + b * A + d] * third[(c * A + d) * A + a];
            }
          Ob[b * A + a] += sum;
        }
      }
    }
  }
  // (3) The forward pass, top-down, from the output slots' adjoint.
  at::Tensor z_bar = output_bar;
  for (std::size_t l = L; l-- > 0;) {
    const at::Tensor& W = net.weights[l];
    const std::int64_t o = W.size(0), in = W.size(1);
    out.biases[l].add_(z_bar.select(0, 0).sum(0));
    row_major_gemm<T>(true, false, o, in, rows, z_bar.data_ptr<T>(), e.f.inputs[l].data_ptr<T>(), true, out.weights[l].data_ptr<T>());
    at::Tensor x_bar = at::empty({S, B, in}, stacked.options());
    row_major_gemm<T>(false, false, rows, in, o, z_bar.data_ptr<T>(), W.data_ptr<T>(), false, x_bar.data_ptr<T>());
    if (l == 0) {
      out.stacked.add_(x_bar);
      break;
    }
    // Through the activation of the hidden layer below.
    const std::size_t h = l - 1;
    at::Tensor below = at::empty_like(x_bar);
    layer_pass_backward<T>(B * in, S, x_bar.data_ptr<T>(), e.f.pre[h].data_ptr<T>(), e.f.d1[h].data_ptr<T>(), e.f.d2[h].data_ptr<T>(),
                           e.f.d3[h].data_ptr<T>(), d1_bar[h].data_ptr<T>(), d2_bar[h].data_ptr<T>(), pre_bar[h].data_ptr<T>(),
                           below.data_ptr<T>());
    z_bar = below;
  }
  return out;
}

template Adjoints backward<float>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&, const Evaluation&,
                                  const at::Tensor&, const at::Tensor&, const at::Tensor&);
template Adjoints backward<double>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&, const Evaluation&,
                                   const at::Tensor&, const at::Tensor&, const at::Tensor&);

}  // namespace athletes::host_mlp_hessian_detail
