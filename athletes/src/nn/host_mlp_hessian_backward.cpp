// The reverse of host_mlp_hessian's evaluation (host_mlp_hessian_tape.hpp has the formulas it
// reverses): (1) the assembly of J_y and H_y, (2) each output's reverse pass bottom-up, with the
// output map's third derivatives entering through its seeds, (3) the forward pass top-down.
#include <ATen/ATen.h>

#include "athletes/nn/host_layer_kernels.hpp"
#include "host_mlp_hessian_tape.hpp"

namespace athletes::host_mlp_hessian_detail {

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
        const T *g = r.adjoint[l + 1].data_ptr<T>(), *z = e.f.pre[l].data_ptr<T>(), *g1 = e.f.d1[l].data_ptr<T>(),
                *g2 = e.f.d2[l].data_ptr<T>();
        T *d1b = d1_bar[l].data_ptr<T>(), *d2b = d2_bar[l].data_ptr<T>(), *zb = pre_bar[l].data_ptr<T>();
        at::Tensor next = at::empty_like(delta_bar);
        T* Gb = next.data_ptr<T>();
        for (std::int64_t i = 0; i < n; ++i) {
          Gb[i] = g1[i] * Db[i];
          d1b[i] += Db[i] * g[i];
        }
        for (std::int64_t k = 1; k < S; ++k) {
          const T *dk = Db + k * n, *zk = z + k * n, *gk_ = g + k * n;
          T *Gk = Gb + k * n, *zbk = zb + k * n;
          for (std::int64_t i = 0; i < n; ++i) {
            Gb[i] += g2[i] * zk[i] * dk[i];
            Gk[i] = g1[i] * dk[i];
            d1b[i] += dk[i] * gk_[i];
            d2b[i] += dk[i] * zk[i] * g[i];
            zbk[i] += dk[i] * g2[i] * g[i];
          }
        }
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
    // x⁰ = σ(z⁰), x_k = σ' ż_k below: z̄_k = σ' x̄_k + ż̄_k, z̄⁰ = σ' x̄⁰ + Σ_k σ'' ż_k x̄_k + σ'' σ̄' + σ''' σ̄''.
    const std::size_t h = l - 1;
    const std::int64_t n = B * in;
    const T *xb = x_bar.data_ptr<T>(), *z = e.f.pre[h].data_ptr<T>(), *g1 = e.f.d1[h].data_ptr<T>(), *g2 = e.f.d2[h].data_ptr<T>(),
            *g3 = e.f.d3[h].data_ptr<T>(), *d1b = d1_bar[h].data_ptr<T>(), *d2b = d2_bar[h].data_ptr<T>(), *zb = pre_bar[h].data_ptr<T>();
    at::Tensor below = at::empty_like(x_bar);
    T* Zb = below.data_ptr<T>();
    for (std::int64_t i = 0; i < n; ++i) Zb[i] = g1[i] * xb[i] + g2[i] * d1b[i] + g3[i] * d2b[i];
    for (std::int64_t k = 1; k < S; ++k) {
      const T *xk = xb + k * n, *zk = z + k * n, *zbk = zb + k * n;
      T* Zk = Zb + k * n;
      for (std::int64_t i = 0; i < n; ++i) {
        Zb[i] += g2[i] * zk[i] * xk[i];
        Zk[i] = g1[i] * xk[i] + zbk[i];
      }
    }
    z_bar = below;
  }
  return out;
}

template Adjoints backward<float>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&, const Evaluation&,
                                  const at::Tensor&, const at::Tensor&, const at::Tensor&);
template Adjoints backward<double>(const at::Tensor&, const at::Tensor&, const MlpJetLayers&, const MlpOutputMap&, const Evaluation&,
                                   const at::Tensor&, const at::Tensor&, const at::Tensor&);

}  // namespace athletes::host_mlp_hessian_detail
