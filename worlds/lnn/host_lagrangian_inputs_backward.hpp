#pragma once
// The reverse of host_lagrangian_inputs (host_lagrangian_inputs.hpp): from the adjoints of the
// network input's jet — z, its tangents and curvatures along the N + 1 Euler–Lagrange directions,
// ∂z/∂q — back to the state x and to the action's jet (its value, and in full mode the actor's
// Jacobian and Hessian in x). Dreaming needs it to carry the Lagrangian step's adjoints on to the
// actor without the features' graph of small ATen operators. Row by row, as the forward: each
// row's base features are evaluated again (a few sin and cos), then reversed in the opposite
// order: the action, the degree-2 products, the standardisation, the base features.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "worlds/lnn/host_lagrangian_inputs.hpp"

namespace athletes {

/// The adjoints of host_lagrangian_inputs' outputs (same layouts); curvatures may be nullptr
/// (their adjoint is zero).
template <class T>
struct HostLagrangianInputsAdjoints {
  const T* z = nullptr;           // [B, F]
  const T* tangents = nullptr;    // [B, K, F]
  const T* curvatures = nullptr;  // [B, F, K, K]
  const T* jacobian_q = nullptr;  // [B, F, N]
};

/// Writes x_bar [B, 2N] and value_bar [B, U]; jacobian_bar [B, U, 2N] and hessian_bar
/// [B, U, 2N, 2N] where the action carries those derivatives (action.jacobian, action.hessian).
/// value_bar is the adjoint of action.value as passed (already scaled).
/// (For StaticN coordinates, 0: enc.n at run time, as host_lagrangian_inputs_for.)
template <class T, int StaticN>
void host_lagrangian_inputs_backward_for(const StateEncoding& enc, const T* mean, const T* inv_std, const T* x, std::int64_t B,
                                         const HostActionJet<T>& action, const HostLagrangianInputsAdjoints<T>& bar, T* x_bar,
                                         T* value_bar, T* jacobian_bar, T* hessian_bar) {
  (void)mean;  // a constant shift: no adjoint
  const std::int64_t N = StaticN > 0 ? StaticN : enc.n, K = N + 1, D = 2 * N, m = enc.base_size(), S = enc.size(), F = S + action.width;
  using R = T;
  // The forward's base features (value, tangent, curvature, ∂/∂q) and their adjoints.
  std::vector<R> bv(m), bt(m * K), bc(m * K * K), bg(m * N), xb(D);
  std::vector<R> base_v_bar(m), base_t_bar(m * K), base_c_bar(m * K * K), base_g_bar(m * N), sym(K * K);
  struct Coordinate {  // g(q_i) with g's first three derivatives, in the forward's order
    std::int64_t i;
    R d1, d2, d3;
  };
  std::vector<Coordinate> coordinates;
  coordinates.reserve(static_cast<std::size_t>(m));
  for (std::int64_t b = 0; b < B; ++b) {
    for (std::int64_t d = 0; d < D; ++d) xb[d] = x[b * D + d];
    std::fill(bt.begin(), bt.end(), R(0));
    std::fill(bc.begin(), bc.end(), R(0));
    std::fill(bg.begin(), bg.end(), R(0));
    coordinates.clear();
    std::int64_t f = 0;
    auto coordinate = [&](std::int64_t i, R value, R d1, R d2, R d3) {
      const R v = xb[N + i];
      bv[f] = value;
      bt[f * K + N] = d1 * v;
      bc[(f * K + N) * K + N] = d2 * v * v;
      bg[f * N + i] = d1;
      coordinates.push_back({i, d1, d2, d3});
      ++f;
    };
    for (const std::int64_t i : enc.angles) coordinate(i, std::sin(xb[i]), std::cos(xb[i]), -std::sin(xb[i]), -std::cos(xb[i]));
    for (std::size_t a = 0; a < enc.angles.size(); ++a) {  // sin q_i and cos q_i again: the first loop's values
      const std::int64_t i = coordinates[a].i;
      const R sin = bv[static_cast<std::int64_t>(a)], cos = coordinates[a].d1;
      coordinate(i, cos, -sin, -cos, sin);
    }
    if (enc.raw_angles)
      for (const std::int64_t i : enc.angles) {  // the wrapped angle (ops::wrap_angle's remainder): piecewise the identity
        const R shifted = xb[i] + R(M_PI), period = R(2 * M_PI);
        coordinate(i, shifted - period * std::floor(shifted / period) - R(M_PI), 1, 0, 0);
      }
    for (const std::int64_t i : enc.others) coordinate(i, xb[i], 1, 0, 0);
    for (std::int64_t j = 0; j < N; ++j, ++f) {
      bv[f] = xb[N + j];
      bt[f * K + j] = 1;
    }

    const T* zb = bar.z + b * F;
    const T* tb = bar.tangents + b * K * F;
    const T* cb = bar.curvatures ? bar.curvatures + b * F * K * K : nullptr;
    const T* gb = bar.jacobian_q + b * F * N;
    T* xbar = x_bar + b * D;
    for (std::int64_t d = 0; d < D; ++d) xbar[d] = 0;
    auto scale = [&](std::int64_t out) { return inv_std ? static_cast<R>(inv_std[out]) : R(1); };

    // The action: z = value; along V the actor's Jacobian and Hessian, contracted with q̇.
    for (std::int64_t u = 0; u < action.width; ++u) {
      const std::int64_t out = S + u;
      value_bar[b * action.width + u] = zb[out];
      if (!action.jacobian) continue;
      const R s = action.inverse_scale[u];
      const T* J = action.jacobian + (b * action.width + u) * D;
      T* Jb = jacobian_bar + (b * action.width + u) * D;
      for (std::int64_t d = 0; d < D; ++d) Jb[d] = 0;
      for (std::int64_t k = 0; k < N; ++k) Jb[N + k] += tb[k * F + out] * s;
      const R along = tb[N * F + out] * s;
      for (std::int64_t i = 0; i < N; ++i) {
        Jb[i] += along * xb[N + i] + gb[out * N + i] * s;
        xbar[N + i] += along * J[i];
      }
      if (!action.hessian) continue;
      const T* H = action.hessian + (b * action.width + u) * D * D;
      T* Hb = hessian_bar + (b * action.width + u) * D * D;
      for (std::int64_t d = 0; d < D * D; ++d) Hb[d] = 0;
      if (!cb) continue;
      const T* c = cb + out * K * K;
      for (std::int64_t k = 0; k < N; ++k)
        for (std::int64_t l = 0; l < N; ++l) Hb[(N + k) * D + N + l] += c[k * K + l] * s;
      for (std::int64_t k = 0; k < N; ++k) {
        const R kq = c[k * K + N] * s, qk = c[N * K + k] * s;
        for (std::int64_t i = 0; i < N; ++i) {
          Hb[(N + k) * D + i] += kq * xb[N + i];
          Hb[i * D + N + k] += qk * xb[N + i];
          xbar[N + i] += kq * H[(N + k) * D + i] + qk * H[i * D + N + k];
        }
      }
      const R qq = c[N * K + N] * s;
      for (std::int64_t i = 0; i < N; ++i)
        for (std::int64_t j = 0; j < N; ++j) {
          Hb[i * D + j] += qq * xb[N + i] * xb[N + j];
          xbar[N + i] += qq * (H[i * D + j] + H[j * D + i]) * xb[N + j];
        }
    }

    // The standardisation of the base features, then the degree-2 products b_i b_j (i ≤ j).
    for (std::int64_t i = 0; i < m; ++i) {
      const R s = scale(i);
      base_v_bar[i] = zb[i] * s;
      for (std::int64_t k = 0; k < K; ++k) base_t_bar[i * K + k] = tb[k * F + i] * s;
      for (std::int64_t k = 0; k < K * K; ++k) base_c_bar[i * K * K + k] = cb ? cb[i * K * K + k] * s : R(0);
      for (std::int64_t q = 0; q < N; ++q) base_g_bar[i * N + q] = gb[i * N + q] * s;
    }
    if (enc.degree >= 2) {
      std::int64_t out = m;
      for (std::int64_t i = 0; i < m; ++i)
        for (std::int64_t j = i; j < m; ++j, ++out) {
          const R s = scale(out), vbar = zb[out] * s;
          const R* ti = &bt[i * K];
          const R* tj = &bt[j * K];
          R vi = vbar * bv[j], vj = vbar * bv[i];
          for (std::int64_t k = 0; k < K; ++k) {
            const R tbar = tb[k * F + out] * s;
            vi += tbar * tj[k];
            vj += tbar * ti[k];
            base_t_bar[j * K + k] += tbar * bv[i];
            base_t_bar[i * K + k] += tbar * bv[j];
          }
          if (cb) {
            const T* cbar = cb + out * K * K;
            for (std::int64_t k = 0; k < K; ++k)
              for (std::int64_t l = 0; l < K; ++l) {
                const R c = cbar[k * K + l] * s;
                vi += c * bc[(j * K + k) * K + l];
                vj += c * bc[(i * K + k) * K + l];
                base_c_bar[(j * K + k) * K + l] += c * bv[i];
                base_c_bar[(i * K + k) * K + l] += c * bv[j];
                sym[k * K + l] = c;
              }
            // c_kl ∋ t_ik t_jl + t_jk t_il: with S = C̄ + C̄ᵀ, t̄_ia += Σ_l S_al t_jl and t̄_ja += Σ_l S_al t_il.
            for (std::int64_t a = 0; a < K; ++a)
              for (std::int64_t l = 0; l < K; ++l) {
                const R sal = sym[a * K + l] + sym[l * K + a];
                base_t_bar[i * K + a] += sal * tj[l];
                base_t_bar[j * K + a] += sal * ti[l];
              }
          }
          for (std::int64_t q = 0; q < N; ++q) {
            const R gbar = gb[out * N + q] * s;
            vi += gbar * bg[j * N + q];
            vj += gbar * bg[i * N + q];
            base_g_bar[j * N + q] += gbar * bv[i];
            base_g_bar[i * N + q] += gbar * bv[j];
          }
          base_v_bar[i] += vi;
          base_v_bar[j] += vj;
        }
    }

    // The base features: g(q_i) carries value g, tangent g'·q̇_i, curvature g''·q̇_i², ∂/∂q_i g'.
    for (std::size_t c = 0; c < coordinates.size(); ++c) {
      const auto& [i, d1, d2, d3] = coordinates[c];
      const std::int64_t fc = static_cast<std::int64_t>(c);
      const R v = xb[N + i], tN = base_t_bar[fc * K + N], cNN = base_c_bar[(fc * K + N) * K + N];
      xbar[i] += base_v_bar[fc] * d1 + tN * d2 * v + cNN * d3 * v * v + base_g_bar[fc * N + i] * d2;
      xbar[N + i] += tN * d1 + cNN * d2 * 2 * v;
    }
    for (std::int64_t j = 0; j < N; ++j) xbar[N + j] += base_v_bar[static_cast<std::int64_t>(coordinates.size()) + j];
  }
}

template <class T>
void host_lagrangian_inputs_backward(const StateEncoding& enc, const T* mean, const T* inv_std, const T* x, std::int64_t B,
                                     const HostActionJet<T>& action, const HostLagrangianInputsAdjoints<T>& bar, T* x_bar,
                                     T* value_bar, T* jacobian_bar, T* hessian_bar) {
  with_coordinate_count(enc.n, [&](auto n) {
    host_lagrangian_inputs_backward_for<T, decltype(n)::value>(enc, mean, inv_std, x, B, action, bar, x_bar, value_bar, jacobian_bar,
                                                               hessian_bar);
  });
}

}  // namespace athletes
