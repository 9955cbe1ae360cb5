// The passes the LNNc host kernels are made of (host_lagrangian_fit.hpp): the forward pass of
// the Lagrangian's terms and q̈, one row's way back from q̈'s adjoint, and the layers' reverse
// pass. Included by host_lagrangian_kernels.cpp once per instruction set, inside a namespace of
// its own, with ATHLETES_LNN_TARGET its target attribute (no include guard, no includes: the
// includer has them).

template <class T>
ATHLETES_LNN_TARGET T wrap_angle(T d) {
  const T period = T(2 * M_PI);
  const T a = d + T(M_PI);
  return a - period * std::floor(a / period) - T(M_PI);
}

// Σ_j a_j b_j over doubles in eight running sums, so that the loop vectorises without
// reassociating one sum (as one sum it ran scalar: ~14 % of a Hopper-size fit step, perf).
ATHLETES_LNN_TARGET inline double lane_dot(std::int64_t n, const double* __restrict a, const double* __restrict b) {
  double lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::int64_t j = 0;
  for (; j + 8 <= n; j += 8)
    for (int q = 0; q < 8; ++q) lanes[q] += a[j + q] * b[j + q];
  double sum = 0;
  for (; j < n; ++j) sum += a[j] * b[j];
  for (const double lane : lanes) sum += lane;
  return sum;
}

// One layer's term tᵀ diag(c) t of one row's Hessian in the K directions, added to the upper
// triangle of hess [K, K]: each entry Σ_j (c_j t_ij) t_kj in double. The products c ⊙ t_i and
// the tangents are converted to double once a row (`ct`, `td`: [K, H] scratch), not in each of
// the K(K + 1)/2 sums (fewer conversions; what remains is bound by reading the tangents, perf).
template <class T>
ATHLETES_LNN_TARGET void add_curvature_term(std::int64_t K, std::int64_t H, const T* __restrict c, const T* __restrict t,
                                            double* __restrict ct, double* __restrict td, double* hess) {
  for (std::int64_t i = 0; i < K; ++i)
    for (std::int64_t j = 0; j < H; ++j) {
      td[i * H + j] = static_cast<double>(t[i * H + j]);
      ct[i * H + j] = static_cast<double>(c[j]) * td[i * H + j];
    }
  for (std::int64_t i = 0; i < K; ++i)
    for (std::int64_t k = i; k < K; ++k) hess[i * K + k] += lane_dot(H, ct + i * H, td + k * H);
}

// `stage`: q̈ alone (any integrator; the caller integrates).
template <class T>
ATHLETES_LNN_TARGET void check_problem(const HostLagrangianProblem& p, const std::vector<HostLagrangianLayer<T>>& hidden, bool stage = false) {
  const bool supported = stage ? HostLagrangianProblem::supported(p.activation) : HostLagrangianProblem::supported(p.activation, p.integrator);
  if (!supported || hidden.empty()) throw std::invalid_argument("host_lagrangian: unsupported activation, integrator or depth");
}

// The fused fit and step integrate q̈ themselves and have no force's adjoint to give back.
template <class T>
ATHLETES_LNN_TARGET void check_fused(const HostLagrangianInputs<T>& in) {
  if (in.force) throw std::invalid_argument("host_lagrangian: the fused fit and step take no generalised force (the stages do)");
}

// Values, σ's derivatives and the tangents in the K directions bottom-up, then the adjoint chain
// δ top-down: all but the per-row algebra (row_terms), over the whole batch.
template <class T>
ATHLETES_LNN_TARGET void forward_layers(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                        const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, Tape<T>& tape) {
  const std::int64_t B = p.rows, F = p.features, N = p.coordinates, K = N + 1;
  const std::size_t layers = hidden.size();
  auto& [h, d1, d2, d3, t, s, E, c, delta, A_all, M_all, qdd_all, indefinite] = tape;
  h.resize(layers), d1.resize(layers), d2.resize(layers), d3.resize(layers), t.resize(layers), s.resize(layers);
  E.resize(layers), c.resize(layers), delta.resize(layers + 1);
  const T* below = in.z;
  const T* below_s = in.tangents;
  std::int64_t width = F;
  for (std::size_t l = 0; l < layers; ++l) {
    const auto& layer = hidden[l];
    if (layer.in != width) throw std::invalid_argument("host_lagrangian: layer widths do not chain");
    const std::int64_t H = layer.out;
    h[l].resize(B * H);
    d1[l].resize(B * H);
    d2[l].resize(B * H);
    d3[l].resize(B * H);
    row_major_gemm(false, true, B, H, width, below, layer.W, false, h[l].data());
    const bool value_used = l + 1 < layers;
    activation_derivatives(p.activation, 0.01, layer.b, B, H, value_used, h[l].data(), d1[l].data(), d2[l].data(), d3[l].data());
    t[l].resize(B * K * H);
    row_major_gemm(false, true, B * K, H, width, below_s, layer.W, false, t[l].data());
    if (value_used) {  // the inputs' tangents of the layer above (the top layer's are not needed)
      s[l].resize(B * K * H);
      for (std::int64_t b = 0; b < B; ++b)
        for (std::int64_t k = 0; k < K; ++k)
          for (std::int64_t j = 0; j < H; ++j) s[l][(b * K + k) * H + j] = d1[l][b * H + j] * t[l][(b * K + k) * H + j];
    }
    below = h[l].data();
    below_s = s[l].data();
    width = H;
  }
  delta[layers].resize(B * width);
  for (std::int64_t b = 0; b < B; ++b) std::copy(head, head + width, delta[layers].begin() + b * width);
  for (std::size_t l = layers; l-- > 0;) {
    const std::int64_t H = hidden[l].out;
    E[l].resize(B * H);
    c[l].resize(B * H);
    for (std::int64_t i = 0; i < B * H; ++i) {
      E[l][i] = delta[l + 1][i] * d1[l][i];
      c[l][i] = delta[l + 1][i] * d2[l][i];
    }
    delta[l].resize(B * hidden[l].in);
    row_major_gemm(false, false, B, hidden[l].in, H, E[l].data(), hidden[l].W, false, delta[l].data());
  }
  A_all.assign(B * N * N, 0.0);
  M_all.assign(B * N * N, 0.0);
  qdd_all.assign(B * N, 0.0);
  indefinite = 0;
}

// What row_terms works in, allocated once a batch.
struct RowScratch {
  std::vector<double> hess, rhs;
  Buffer<double> ct, td;  // [K, widest layer]
  template <class T>
  RowScratch(const HostLagrangianProblem& p, const std::vector<HostLagrangianLayer<T>>& hidden)
      : hess((p.coordinates + 1) * (p.coordinates + 1)), rhs(p.coordinates) {
    std::int64_t widest = 0;
    for (const auto& layer : hidden) widest = std::max(widest, layer.out);
    ct.resize((p.coordinates + 1) * widest), td.resize((p.coordinates + 1) * widest);
  }
};

// One row's Euler–Lagrange terms and q̈ into the tape (A, M, q̈; `indefinite` counted), from
// forward_layers' tape: false where q̈ is not finite. The per-row algebra (a few dozen numbers)
// runs in double whatever T: the terms cancel (∇_q L − C q̇) and M⁻¹ amplifies, and double costs
// nothing at this size. Callers that go back through the row (row_backward) do so right after,
// while its tangents are still in cache.
template <class T>
ATHLETES_LNN_TARGET bool row_terms(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                   const std::vector<HostLagrangianLayer<T>>& hidden, Tape<T>& tape, std::int64_t b, RowScratch& scratch) {
  using R = double;
  const std::int64_t F = p.features, N = p.coordinates, K = N + 1;
  const Buffer<T>& dz = tape.delta[0];  // ∂L/∂z [B, F]
  std::vector<R>& hess = scratch.hess;
  std::vector<R>& rhs = scratch.rhs;
  std::fill(hess.begin(), hess.end(), R(0));
  for (std::size_t l = 0; l < hidden.size(); ++l) {
    const std::int64_t H = hidden[l].out;
    add_curvature_term(K, H, tape.c[l].data() + b * H, tape.t[l].data() + b * K * H, scratch.ct.data(), scratch.td.data(), hess.data());
  }
  for (std::int64_t i = 0; i < K; ++i)
    for (std::int64_t k = 0; k < i; ++k) hess[i * K + k] = hess[k * K + i];
  if (in.curvatures)
    for (std::int64_t f = 0; f < F; ++f) {
      const R w = dz[b * F + f];
      const T* hf = in.curvatures + (b * F + f) * K * K;
      for (std::int64_t i = 0; i < K * K; ++i) hess[i] += w * hf[i];
    }
  R* M = tape.M.data() + b * N * N;
  R* A = tape.A.data() + b * N * N;
  R* qdd = tape.qdd.data() + b * N;
  for (std::int64_t i = 0; i < N; ++i) {
    R gq = 0;
    for (std::int64_t f = 0; f < F; ++f) gq += static_cast<R>(in.jacobian_q[(b * F + f) * N + i]) * dz[b * F + f];
    rhs[i] = gq - hess[i * K + N];  // ∇_q L − C q̇
    if (in.force) rhs[i] += static_cast<R>(in.force[b * N + i]);  // + Q
    for (std::int64_t j = 0; j < N; ++j) {
      M[i * N + j] = hess[i * K + j] + (i == j ? 2 * p.velocity_regularizer : 0.0);
      A[i * N + j] = M[i * N + j] + (i == j ? p.mass_regularizer : 0.0);
    }
  }
  if (!small::cholesky_exists(A, N)) ++tape.indefinite;
  if (N == 1) qdd[0] = rhs[0] / A[0];
  else small::solve(A, rhs.data(), N, false, qdd);
  bool finite = true;
  for (std::int64_t i = 0; i < N; ++i) finite = finite && std::isfinite(qdd[i]);
  return finite;
}

// forward_layers, then every row's terms and q̈. False where q̈ is not finite, unless
// `row_failures` counts such rows (their q̈ stays NaN; an integrator stage's caller drops them).
template <class T>
ATHLETES_LNN_TARGET bool forward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in, const std::vector<HostLagrangianLayer<T>>& hidden,
             const T* head, Tape<T>& tape, std::int64_t* row_failures = nullptr) {
  forward_layers(p, in, hidden, head, tape);
  RowScratch scratch(p, hidden);
  const std::int64_t N = p.coordinates;
  for (std::int64_t b = 0; b < p.rows; ++b) {
    if (row_terms(p, in, hidden, tape, b, scratch)) continue;
    if (!row_failures) return false;
    ++*row_failures;
    double* qdd = tape.qdd.data() + b * N;
    std::fill(qdd, qdd + N, std::numeric_limits<double>::quiet_NaN());
  }
  return true;
}

// The mass penalty's term of one row, relu(−λ_min(sym M))² with λ's gradient v vᵀ: returns λ
// (NaN where it is not finite) and, where λ < 0, writes `weight` · dλ²/dM into the [K, K] block
// G of the row's Hessian (the rest of G untouched).
ATHLETES_LNN_TARGET inline double mass_penalty_row(const double* M, std::int64_t N, double weight, std::vector<double>& eig, double* G) {
  const std::int64_t K = N + 1;
  std::vector<double> S(N * N);
  for (std::int64_t i = 0; i < N; ++i)
    for (std::int64_t j = 0; j < N; ++j) S[i * N + j] = 0.5 * (M[i * N + j] + M[j * N + i]);
  const double lambda = N == 1 ? S[0] : small::least_eigenpair(S, N, eig);
  if (N == 1) eig.assign(1, 1.0);
  if (!std::isfinite(lambda)) return std::numeric_limits<double>::quiet_NaN();
  if (lambda < 0)
    for (std::int64_t i = 0; i < N; ++i)
      for (std::int64_t j = 0; j < N; ++j) G[i * K + j] = weight * 2 * lambda * eig[i] * eig[j];
  return lambda;
}

// Sixteen floats (eight doubles) as one value: GCC's vector extension, elementwise IEEE
// arithmetic like the scalar code's (one AVX-512 register in that copy, four SSE registers in the
// baseline).
// Loaded and stored by memcpy (unaligned); no function takes or returns one (the baseline
// copy's calling convention would differ from the AVX-512 copy's).
template <class T>
struct Lanes {
  typedef T type __attribute__((vector_size(64)));
  static constexpr std::int64_t count = 64 / sizeof(T);
};

// One row's t̄_i = c ⊙ Σ_k P_ik t_k [K, H] and c̄ = Σ_ik G_ik t_i ⊙ t_k [H] of a layer, a vector
// of units at a time with the sums in registers: each unit's terms in the order of the plain
// loops (k inner, i outer), so the numbers are theirs; the K² passes over the row's buffers they
// made (a load and a store of t̄ and c̄ for every term) were ~13 % of a Hopper-size fit step (perf).
// P and G [K, K] in double, each term's weight rounded to T as the plain loops rounded it.
template <class T>
ATHLETES_LNN_TARGET void unit_adjoints(std::int64_t K, std::int64_t H, const double* __restrict P, const double* __restrict G, const T* __restrict t,
                                       const T* __restrict c, T* __restrict t_bar, T* __restrict c_bar) {
  using V = typename Lanes<T>::type;
  constexpr std::int64_t width = Lanes<T>::count;
  std::int64_t j0 = 0;
  for (; j0 + width <= H; j0 += width) {
    V cs = {}, ti, tk, cj;
    std::memcpy(&cj, c + j0, sizeof cj);
    for (std::int64_t i = 0; i < K; ++i) {
      V ts = {};
      std::memcpy(&ti, t + i * H + j0, sizeof ti);
      for (std::int64_t k = 0; k < K; ++k) {
        std::memcpy(&tk, t + k * H + j0, sizeof tk);
        ts += static_cast<T>(P[i * K + k]) * tk;
        cs += static_cast<T>(G[i * K + k]) * ti * tk;
      }
      ts *= cj;
      std::memcpy(t_bar + i * H + j0, &ts, sizeof ts);
    }
    std::memcpy(c_bar + j0, &cs, sizeof cs);
  }
  for (std::int64_t j = j0; j < H; ++j) {  // the units the vectors leave, one by one
    T cs = 0;
    for (std::int64_t i = 0; i < K; ++i) {
      T ts = 0;
      for (std::int64_t k = 0; k < K; ++k) {
        ts += static_cast<T>(P[i * K + k]) * t[k * H + j];
        cs += static_cast<T>(G[i * K + k]) * t[i * H + j] * t[k * H + j];
      }
      t_bar[i * H + j] = ts * c[j];
    }
    c_bar[j] = cs;
  }
}

// One row's way back from q̈'s adjoint (and an extra adjoint `extra_G` [K, K] of the row's
// Hessian block, the mass penalty's) to ∂L/∂z's adjoint and the layers' t̄ and c̄; and, where
// asked, to the adjoints of the row's input curvatures and ∂z/∂q.
template <class T>
ATHLETES_LNN_TARGET void row_backward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in, const std::vector<HostLagrangianLayer<T>>& hidden,
                  const Tape<T>& tape, std::int64_t b, const double* qdd_bar, const double* extra_G, Buffer<T>& dz_bar,
                  std::vector<Buffer<T>>& t_bar, std::vector<Buffer<T>>& c_bar, T* curvatures_bar, T* jacobian_q_bar,
                  T* force_bar = nullptr) {
  using R = double;
  const std::int64_t F = p.features, N = p.coordinates, K = N + 1;
  const R* A = tape.A.data() + b * N * N;
  const R* qdd = tape.qdd.data() + b * N;
  std::vector<R> r_bar(N), G(K * K, 0.0), P(K * K);
  // Through the solve: q̈ = A⁻¹ r ⇒ r̄ = A⁻ᵀ q̈̄, Ā = −r̄ q̈ᵀ (Ā = M̄).
  if (N == 1) r_bar[0] = qdd_bar[0] / A[0];
  else small::solve(A, qdd_bar, N, true, r_bar.data());
  if (force_bar)  // Q enters r as it is: Q̄ = r̄
    for (std::int64_t i = 0; i < N; ++i) force_bar[b * N + i] = static_cast<T>(r_bar[i]);
  for (std::int64_t i = 0; i < N; ++i) {
    for (std::int64_t j = 0; j < N; ++j) G[i * K + j] = -r_bar[i] * qdd[j];
    G[i * K + N] = -r_bar[i];  // C q̇ enters r with a minus sign
  }
  if (extra_G)
    for (std::int64_t i = 0; i < K * K; ++i) G[i] += extra_G[i];
  for (std::int64_t i = 0; i < K; ++i)
    for (std::int64_t k = 0; k < K; ++k) P[i * K + k] = G[i * K + k] + G[k * K + i];

  // Ḡ back to ∂L/∂z (through Σ_f ∂L/∂z_f Vᵀ∇²z_f V and ∇_q L) and to the layers' t_l and c_l.
  const Buffer<T>& dz = tape.delta[0];
  for (std::int64_t f = 0; f < F; ++f) {
    R sum = 0;
    if (in.curvatures) {
      const T* hf = in.curvatures + (b * F + f) * K * K;
      for (std::int64_t i = 0; i < K * K; ++i) sum += G[i] * hf[i];
      if (curvatures_bar) {
        T* out = curvatures_bar + (b * F + f) * K * K;
        for (std::int64_t i = 0; i < K * K; ++i) out[i] = static_cast<T>(dz[b * F + f] * G[i]);
      }
    }
    for (std::int64_t i = 0; i < N; ++i) sum += in.jacobian_q[(b * F + f) * N + i] * r_bar[i];
    if (jacobian_q_bar)
      for (std::int64_t i = 0; i < N; ++i) jacobian_q_bar[(b * F + f) * N + i] = static_cast<T>(dz[b * F + f] * r_bar[i]);
    dz_bar[b * F + f] = static_cast<T>(sum);
  }
  // t̄_i = c ⊙ Σ_k P_ik t_k and c̄ = Σ_ik G_ik t_i ⊙ t_k over the units (K terms a unit, in T).
  for (std::size_t l = 0; l < hidden.size(); ++l) {
    const std::int64_t H = hidden[l].out;
    unit_adjoints<T>(K, H, P.data(), G.data(), tape.t[l].data() + b * K * H, tape.c[l].data() + b * H, t_bar[l].data() + b * K * H,
                     c_bar[l].data() + b * H);
  }
}

// above = Ē ⊙ σ' + c̄ ⊙ σ'' and ā = (Ē ⊙ σ'' + c̄ ⊙ σ''') ⊙ δ over a layer: distinct arrays
// (restrict), so that the loop vectorises (inline it stayed scalar: ~20 % of the fit's own time).
template <class T>
ATHLETES_LNN_TARGET void chain_adjoints(std::int64_t n, const T* __restrict e_bar, const T* __restrict c_bar, const T* __restrict g1,
                    const T* __restrict g2, const T* __restrict g3, const T* __restrict delta, T* __restrict above,
                    T* __restrict a_bar) {
  for (std::int64_t i = 0; i < n; ++i) {
    above[i] = e_bar[i] * g1[i] + c_bar[i] * g2[i];
    a_bar[i] = (e_bar[i] * g2[i] + c_bar[i] * g3[i]) * delta[i];
  }
}

// The reverse pass of the layers from ∂L/∂z's adjoint and the t̄, c̄ of every row: to the
// parameters (where `parameters`) and to the network input's value and tangents (where given).
template <class T>
ATHLETES_LNN_TARGET void reverse_layers(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in, const std::vector<HostLagrangianLayer<T>>& hidden,
                    const Tape<T>& tape, Buffer<T> below_bar, std::vector<Buffer<T>>& t_bar,
                    const std::vector<Buffer<T>>& c_bar, bool parameters, T* grad_head, T* z_bar, T* tangents_bar) {
  const std::int64_t B = p.rows, K = p.coordinates + 1;
  const std::size_t layers = hidden.size();
  const auto& [h, d1, d2, d3, t, s, E, c, delta, A_all, M_all, qdd_all, indefinite] = tape;
  // (1) The adjoint chain δ (computed top-down) is reversed bottom-up: δ_l = E_{l} W_l with
  // E = δ_{l+1} ⊙ σ', c = δ_{l+1} ⊙ σ''.
  std::vector<Buffer<T>> a_bar(layers);
  Buffer<T> E_bar;
  for (std::size_t l = 0; l < layers; ++l) {
    const auto& layer = hidden[l];
    const std::int64_t H = layer.out;
    E_bar.resize(B * H);
    row_major_gemm(false, true, B, H, layer.in, below_bar.data(), layer.W, false, E_bar.data());
    if (parameters) row_major_gemm(true, false, H, layer.in, B, E[l].data(), below_bar.data(), true, layer.grad_W);
    a_bar[l].resize(B * H);
    Buffer<T> above_bar(B * H);
    chain_adjoints<T>(B * H, E_bar.data(), c_bar[l].data(), d1[l].data(), d2[l].data(), d3[l].data(), delta[l + 1].data(),
                      above_bar.data(), a_bar[l].data());
    below_bar.swap(above_bar);
  }
  const std::int64_t width = hidden.back().out;
  if (parameters)
    for (std::int64_t b = 0; b < B; ++b)
      for (std::int64_t j = 0; j < width; ++j) grad_head[j] += below_bar[b * width + j];

  // (2) Tangents and values (computed bottom-up) are reversed top-down.
  Buffer<T> s_bar, h_bar;  // from the layer above
  for (std::size_t l = layers; l-- > 0;) {
    const auto& layer = hidden[l];
    const std::int64_t H = layer.out;
    Buffer<T>& tbar = t_bar[l];
    Buffer<T>& abar = a_bar[l];
    if (l + 1 < layers) {
      Buffer<T> st(H);  // Σ_k s̄_k ⊙ t_k of a row
      for (std::int64_t b = 0; b < B; ++b) {
        const T *g1 = d1[l].data() + b * H, *g2 = d2[l].data() + b * H, *hb = h_bar.data() + b * H;
        std::fill(st.begin(), st.end(), T(0));
        for (std::int64_t k = 0; k < K; ++k) {
          const std::int64_t row = (b * K + k) * H;
          const T *sb = s_bar.data() + row, *tk = t[l].data() + row;
          T* out = tbar.data() + row;
          for (std::int64_t j = 0; j < H; ++j) {
            out[j] += g1[j] * sb[j];
            st[j] += sb[j] * tk[j];
          }
        }
        T* ab = abar.data() + b * H;
        for (std::int64_t j = 0; j < H; ++j) ab[j] += g2[j] * st[j] + g1[j] * hb[j];
      }
    }
    if (parameters) {
      const T* h_below = l == 0 ? in.z : h[l - 1].data();
      const T* s_below = l == 0 ? in.tangents : s[l - 1].data();
      row_major_gemm(true, false, H, layer.in, B, abar.data(), h_below, true, layer.grad_W);
      row_major_gemm(true, false, H, layer.in, B * K, tbar.data(), s_below, true, layer.grad_W);
      for (std::int64_t b = 0; b < B; ++b)
        for (std::int64_t j = 0; j < H; ++j) layer.grad_b[j] += abar[b * H + j];
    }
    if (l > 0) {
      s_bar.resize(B * K * layer.in);
      h_bar.resize(B * layer.in);
      row_major_gemm(false, false, B * K, layer.in, H, tbar.data(), layer.W, false, s_bar.data());
      row_major_gemm(false, false, B, layer.in, H, abar.data(), layer.W, false, h_bar.data());
    } else {
      if (tangents_bar) row_major_gemm(false, false, B * K, layer.in, H, tbar.data(), layer.W, false, tangents_bar);
      if (z_bar) row_major_gemm(false, false, B, layer.in, H, abar.data(), layer.W, false, z_bar);
    }
  }
}
