#pragma once
// The input of LNNc's Lagrangian network and its derivatives in the N + 1 Euler–Lagrange
// directions V = (e_{q̇_1}, …, e_{q̇_N}, (q̇, 0)), row by row on host memory: the state's features
// (StateEncoding: sin, cos and wrapped angles, other coordinates, velocities, their degree-2
// products), standardised, then the scaled action with the actor's derivatives (full mode) or
// none (partial). What host_lagrangian_fit.hpp takes as HostLagrangianInputs, without the ~40
// small ATen operators of the jets (measured at Pendulum size: ~2 ms of a ~6 ms step).
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "worlds/common/state_encoding.hpp"

namespace athletes {

template <class T>
struct HostActionJet {
  std::int64_t width = 0;      // U
  const T* value = nullptr;    // [B, U], already divided by the input scale
  const T* jacobian = nullptr; // [B, U, 2N] with respect to x, or nullptr (partial mode: constant)
  const T* hessian = nullptr;  // [B, U, 2N, 2N], or nullptr
  const T* inverse_scale = nullptr;  // [U]: the derivatives' scale (the value is scaled already)
};

/// Calls f(std::integral_constant<int, N>) for the coordinate counts of the classic-control
/// systems (N = 1–3), f(std::integral_constant<int, 0>) — N read at run time — for others. With N a
/// constant, the rows' loops along the K = N + 1 directions have fixed bounds and unroll
/// (measured on Pendulum's features, 1,024 float32 rows, with sin and cos taken once a row and no
/// allocation inside the row loop: forward 211–217 → 78–81 µs, the reverse pass 187–190 → 148–150).
template <class F>
void with_coordinate_count(std::int64_t n, F&& f) {
  switch (n) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}

/// host_lagrangian_inputs for StaticN coordinates (0: enc.n, read at run time); the same
/// operations in the same order either way, so the results agree bit for bit.
template <class T, int StaticN>
void host_lagrangian_inputs_for(const StateEncoding& enc, const T* mean, const T* inv_std, const T* x, std::int64_t B,
                                const HostActionJet<T>& action, T* z, T* tangents, T* curvatures, T* jacobian_q) {
  const std::int64_t N = StaticN > 0 ? StaticN : enc.n, K = N + 1, D = 2 * N, m = enc.base_size(), S = enc.size(), F = S + action.width;
  // In the model's precision, as the ATen jets compute them (measured: double here did not bring
  // the float32 gradient closer to the float64 one).
  using R = T;
  std::vector<R> bv(m), bt(m * K), bc(m * K * K), bg(m * N), xb(D);  // base features: value, tangent, curvature, ∂/∂q
  std::vector<R> t(K), c(K * K), g(N);  // a product's tangent, curvature, ∂/∂q
  for (std::int64_t b = 0; b < B; ++b) {
    for (std::int64_t d = 0; d < D; ++d) xb[d] = static_cast<R>(x[b * D + d]);
    std::fill(bt.begin(), bt.end(), R(0));
    std::fill(bc.begin(), bc.end(), R(0));
    std::fill(bg.begin(), bg.end(), R(0));
    std::int64_t f = 0;
    // A function g(q_i) of one coordinate: along e_{q̇_k} nothing, along (q̇, 0) g'·q̇_i, curvature g''·q̇_i².
    auto coordinate = [&](std::int64_t i, R value, R d1, R d2) {
      const R v = xb[N + i];
      bv[f] = value;
      bt[f * K + N] = d1 * v;
      bc[(f * K + N) * K + N] = d2 * v * v;
      bg[f * N + i] = d1;
      ++f;
    };
    const std::size_t A = enc.angles.size();
    for (std::size_t a = 0; a < A; ++a) {
      const std::int64_t i = enc.angles[a];
      coordinate(i, std::sin(xb[i]), std::cos(xb[i]), -std::sin(xb[i]));
    }
    for (std::size_t a = 0; a < A; ++a) {  // sin q_i and cos q_i again: the first loop's values
      const std::int64_t i = enc.angles[a];
      const std::int64_t sin_feature = static_cast<std::int64_t>(a);
      coordinate(i, bg[sin_feature * N + i], -bv[sin_feature], -bg[sin_feature * N + i]);
    }
    if (enc.raw_angles)
      for (std::size_t a = 0; a < A; ++a) {
        const std::int64_t i = enc.angles[a];
        const R shifted = xb[i] + R(M_PI), period = R(2 * M_PI);  // ops::wrap_angle's remainder
        coordinate(i, shifted - period * std::floor(shifted / period) - R(M_PI), 1, 0);
      }
    for (const std::int64_t i : enc.others) coordinate(i, xb[i], 1, 0);
    for (std::int64_t j = 0; j < N; ++j) {  // the velocities: along e_{q̇_j} one
      bv[f] = xb[N + j];
      bt[f * K + j] = 1;
      ++f;
    }
    // The features: the base ones, then their products b_i b_j (i ≤ j), standardised.
    T* zb = z + b * F;
    T* tb = tangents + b * K * F;
    T* cb = curvatures + b * F * K * K;
    T* gb = jacobian_q + b * F * N;
    auto emit = [&](std::int64_t out, R value, const R* t, const R* c, const R* g) {
      const R s = inv_std ? static_cast<R>(inv_std[out]) : 1.0;
      zb[out] = static_cast<T>(inv_std ? (value - static_cast<R>(mean[out])) * s : value);
      for (std::int64_t k = 0; k < K; ++k) tb[k * F + out] = static_cast<T>(t[k] * s);
      for (std::int64_t k = 0; k < K * K; ++k) cb[out * K * K + k] = static_cast<T>(c[k] * s);
      for (std::int64_t i = 0; i < N; ++i) gb[out * N + i] = static_cast<T>(g[i] * s);
    };
    for (std::int64_t i = 0; i < m; ++i) emit(i, bv[i], &bt[i * K], &bc[i * K * K], &bg[i * N]);
    if (enc.degree >= 2) {
      std::int64_t out = m;
      for (std::int64_t i = 0; i < m; ++i)
        for (std::int64_t j = i; j < m; ++j, ++out) {
          const R* ti = &bt[i * K];
          const R* tj = &bt[j * K];
          for (std::int64_t k = 0; k < K; ++k) t[k] = bv[i] * tj[k] + bv[j] * ti[k];
          for (std::int64_t k = 0; k < K; ++k)
            for (std::int64_t l = 0; l < K; ++l)
              c[k * K + l] = bv[i] * bc[(j * K + k) * K + l] + bv[j] * bc[(i * K + k) * K + l] + ti[k] * tj[l] + tj[k] * ti[l];
          for (std::int64_t q = 0; q < N; ++q) g[q] = bv[i] * bg[j * N + q] + bv[j] * bg[i * N + q];
          emit(out, bv[i] * bv[j], t.data(), c.data(), g.data());
        }
    }
    // The action: its value, and in full mode the actor's derivatives along V.
    for (std::int64_t u = 0; u < action.width; ++u) {
      const std::int64_t out = S + u;
      zb[out] = action.value[b * action.width + u];
      for (std::int64_t k = 0; k < K; ++k) tb[k * F + out] = T(0);
      for (std::int64_t k = 0; k < K * K; ++k) cb[out * K * K + k] = T(0);
      for (std::int64_t i = 0; i < N; ++i) gb[out * N + i] = T(0);
      if (!action.jacobian) continue;
      const R s = action.inverse_scale[u];
      const T* J = action.jacobian + (b * action.width + u) * D;
      for (std::int64_t k = 0; k < N; ++k) tb[k * F + out] = static_cast<T>(J[N + k] * s);
      R along = 0;
      for (std::int64_t i = 0; i < N; ++i) along += J[i] * xb[N + i];
      tb[N * F + out] = static_cast<T>(along * s);
      for (std::int64_t i = 0; i < N; ++i) gb[out * N + i] = static_cast<T>(J[i] * s);
      if (!action.hessian) continue;
      const T* H = action.hessian + (b * action.width + u) * D * D;
      T* c = cb + out * K * K;
      for (std::int64_t k = 0; k < N; ++k)
        for (std::int64_t l = 0; l < N; ++l) c[k * K + l] = static_cast<T>(H[(N + k) * D + N + l] * s);
      for (std::int64_t k = 0; k < N; ++k) {
        R kq = 0, qk = 0;
        for (std::int64_t i = 0; i < N; ++i) {
          kq += H[(N + k) * D + i] * xb[N + i];
          qk += H[i * D + N + k] * xb[N + i];
        }
        c[k * K + N] = static_cast<T>(kq * s);
        c[N * K + k] = static_cast<T>(qk * s);
      }
      R qq = 0;
      for (std::int64_t i = 0; i < N; ++i)
        for (std::int64_t j = 0; j < N; ++j) qq += xb[N + i] * H[i * D + j] * xb[N + j];
      c[N * K + N] = static_cast<T>(qq * s);
    }
  }
}

/// z [B, F], tangents [B, K, F], curvatures [B, F, K, K] and ∂z/∂q [B, F, N], F = encoding
/// size + U. `mean`, `inv_std` [encoding size] standardise the features (nullptr: none).
template <class T>
void host_lagrangian_inputs(const StateEncoding& enc, const T* mean, const T* inv_std, const T* x, std::int64_t B,
                            const HostActionJet<T>& action, T* z, T* tangents, T* curvatures, T* jacobian_q) {
  with_coordinate_count(enc.n, [&](auto n) {
    host_lagrangian_inputs_for<T, decltype(n)::value>(enc, mean, inv_std, x, B, action, z, tangents, curvatures, jacobian_q);
  });
}

}  // namespace athletes
