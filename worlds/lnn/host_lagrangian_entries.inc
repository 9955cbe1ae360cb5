// The LNNc host kernels' entry points (host_lagrangian_fit.hpp) made of the passes: the fit
// step, the model's step and its reverse pass, an integrator stage and its reverse pass. Included
// by host_lagrangian_kernels.cpp once per instruction set, after host_lagrangian_passes.inc and
// in the same namespace.

// The running sums of a fit over its blocks of rows, added to row by row in the rows' order.
struct FitSums {
  bool finite = true;
  double state_loss = 0, penalty = 0;  // Σ of the error terms, Σ relu(−λ_min)²
  std::int64_t indefinite = 0;
};

// The fit of rows [0, p.rows) of a batch of `total_rows` (the means' denominators): the loss's
// terms added to `sums`, the gradients to the layers' and the head's (sums.finite false: a
// non-finite number appeared, and this block accumulated nothing).
template <class T>
ATHLETES_LNN_TARGET void fit_block(const HostLagrangianProblem& p, std::int64_t total_rows, const HostLagrangianInputs<T>& in,
                                   const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* grad_head, FitSums& sums) {
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1, D = 2 * N;
  const T dt = static_cast<T>(p.dt);
  Tape<T> tape;
  forward_layers(p, in, hidden, head, tape);

  // ---- per row: q̈, the prediction, the loss and its adjoint, the mass penalty, the way back ----
  using R = double;
  std::vector<R> qdd_bar(N), penalty_G(K * K), eig;
  RowScratch scratch(p, hidden);
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  const double count = static_cast<double>(total_rows * D);
  double& state_loss = sums.state_loss;
  double& penalty = sums.penalty;
  for (std::int64_t b = 0; b < B; ++b) {
    if (!row_terms(p, in, hidden, tape, b, scratch)) {  // nothing has been accumulated yet
      sums.finite = false;
      return;
    }
    const R* qdd = tape.qdd.data() + b * N;
    // The prediction in T, as the model predicts it.
    const T* x = in.x + b * D;
    const T* xn = in.x_next + b * D;
    std::fill(qdd_bar.begin(), qdd_bar.end(), R(0));
    for (std::int64_t i = 0; i < N; ++i) {
      const T v_next = x[N + i] + dt * static_cast<T>(qdd[i]);
      const T q_next = x[i] + dt * (p.integrator == Integrator::euler ? x[N + i] : v_next);
      R pred_bar[2];
      const T preds[2] = {q_next, v_next};
      for (int part = 0; part < 2; ++part) {
        const std::int64_t d = part * N + i;
        T diff = preds[part] - xn[d];
        if (in.is_angle[d]) diff = wrap_angle(diff);
        const R e = static_cast<R>(diff / in.delta_scale[d]);
        if (!std::isfinite(e)) {
          sums.finite = false;
          return;
        }
        R e_bar;
        if (p.huber_delta) {
          const R delta_h = *p.huber_delta, a = std::abs(e);
          state_loss += a <= delta_h ? 0.5 * e * e : delta_h * (a - 0.5 * delta_h);
          e_bar = std::clamp(e, -delta_h, delta_h);
        } else {
          state_loss += e * e;
          e_bar = 2 * e;
        }
        pred_bar[part] = e_bar / count / static_cast<R>(in.delta_scale[d]);
      }
      // v' = v + dt q̈; q' = q + dt v' (semi-implicit) or q + dt v (explicit).
      qdd_bar[i] = p.dt * (pred_bar[1] + (p.integrator == Integrator::euler ? 0.0 : p.dt * pred_bar[0]));
    }
    bool penalised = false;
    if (p.mass_penalty > 0) {  // mean relu(−λ_min(sym M))²
      std::fill(penalty_G.begin(), penalty_G.end(), R(0));
      const R lambda = mass_penalty_row(tape.M.data() + b * N * N, N, p.mass_penalty / static_cast<R>(total_rows), eig, penalty_G.data());
      if (!std::isfinite(lambda)) {
        sums.finite = false;
        return;
      }
      if (lambda < 0) {
        penalty += lambda * lambda;
        penalised = true;
      }
    }
    row_backward<T>(p, in, hidden, tape, b, qdd_bar.data(), penalised ? penalty_G.data() : nullptr, dz_bar, t_bar, c_bar, nullptr,
                 nullptr);
  }
  sums.indefinite += tape.indefinite;
  reverse_layers<T>(p, in, hidden, tape, std::move(dz_bar), t_bar, c_bar, /*parameters=*/true, grad_head, nullptr, nullptr);
}

// The rows of a block: as asked, or as many as keep its tape and adjoints within 8 MB, so that
// the passes between the products read what the last product wrote from cache, not memory (a
// fifth of bench/lnn_step's step at CartPole and Hopper sizes; on the kernels alone 64- and
// 128-row blocks did as well as this, 256 and 512 rows up to 20 % worse); the whole batch where
// it fits.
template <class T>
ATHLETES_LNN_TARGET std::int64_t block_rows_of(const HostLagrangianProblem& p, const std::vector<HostLagrangianLayer<T>>& hidden) {
  if (p.block_rows > 0) return p.block_rows;
  const std::int64_t K = p.coordinates + 1;
  std::int64_t per_row = 0;  // h, σ', σ'', σ''', E, c, δ, c̄ [H]; t, s, t̄ [K, H]
  for (const auto& layer : hidden) per_row += (8 + 3 * K) * layer.out * static_cast<std::int64_t>(sizeof(T));
  constexpr std::int64_t budget = 8 << 20;
  return std::max<std::int64_t>(64, budget / std::max<std::int64_t>(per_row, 1));
}

// The inputs of rows [b0, …) of a batch: the per-row pointers offset.
template <class T>
ATHLETES_LNN_TARGET HostLagrangianInputs<T> rows_from(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in, std::int64_t b0) {
  const std::int64_t F = p.features, N = p.coordinates, K = N + 1, D = 2 * N;
  HostLagrangianInputs<T> rows = in;
  rows.z += b0 * F, rows.tangents += b0 * K * F, rows.jacobian_q += b0 * F * N, rows.x += b0 * D;
  if (rows.curvatures) rows.curvatures += b0 * F * K * K;
  if (rows.x_next) rows.x_next += b0 * D;
  if (rows.force) rows.force += b0 * N;
  return rows;
}

// The adjoints of rows [b0, …) (as rows_from).
template <class T>
ATHLETES_LNN_TARGET HostLagrangianInputAdjoints<T> adjoints_from(const HostLagrangianProblem& p, const HostLagrangianInputAdjoints<T>& out,
                                                                 std::int64_t b0) {
  const std::int64_t F = p.features, N = p.coordinates, K = N + 1, D = 2 * N;
  auto offset = [](T* q, std::int64_t by) { return q ? q + by : q; };
  return {offset(out.z_bar, b0 * F), offset(out.tangents_bar, b0 * K * F), offset(out.curvatures_bar, b0 * F * K * K),
          offset(out.jacobian_q_bar, b0 * F * N), offset(out.x_bar, b0 * D), offset(out.force_bar, b0 * N)};
}

// `block(part, rows, b0)` over the batch's blocks of rows in order (part: the problem of rows
// [b0, b0 + part.rows), rows: their inputs); stops at the first that returns false.
template <class T, class Block>
ATHLETES_LNN_TARGET bool for_each_block(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                        const std::vector<HostLagrangianLayer<T>>& hidden, Block&& block) {
  const std::int64_t size = block_rows_of(p, hidden);
  for (std::int64_t b0 = 0; b0 < p.rows; b0 += size) {
    HostLagrangianProblem part = p;
    part.rows = std::min(size, p.rows - b0);
    if (!block(part, rows_from(p, in, b0), b0)) return false;
  }
  return true;
}

template <class T>
ATHLETES_LNN_TARGET HostLagrangianResult fit(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                             const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* grad_head) {
  check_problem(p, hidden);
  check_fused(in);
  const std::int64_t B = p.rows, D = 2 * p.coordinates;
  FitSums sums;
  if (B <= block_rows_of(p, hidden)) {
    fit_block(p, B, in, hidden, head, grad_head, sums);
  } else {
    // The blocks accumulate into gradients of their own, added to the caller's once every block
    // was finite (one that is not leaves the caller's untouched, as a single batch does).
    std::vector<Buffer<T>> grads;
    std::vector<HostLagrangianLayer<T>> layers = hidden;
    for (auto& layer : layers) {
      grads.emplace_back(layer.out * layer.in, T(0));
      layer.grad_W = grads.back().data();
      grads.emplace_back(layer.out, T(0));
      layer.grad_b = grads.back().data();
    }
    Buffer<T> head_grad(hidden.back().out, T(0));
    for_each_block(p, in, hidden, [&](const HostLagrangianProblem& part, const HostLagrangianInputs<T>& rows, std::int64_t) {
      fit_block(part, B, rows, layers, head, head_grad.data(), sums);
      return sums.finite;
    });
    if (sums.finite) {
      for (std::size_t l = 0; l < hidden.size(); ++l) {
        for (std::int64_t i = 0; i < hidden[l].out * hidden[l].in; ++i) hidden[l].grad_W[i] += grads[2 * l][i];
        for (std::int64_t i = 0; i < hidden[l].out; ++i) hidden[l].grad_b[i] += grads[2 * l + 1][i];
      }
      for (std::int64_t i = 0; i < hidden.back().out; ++i) grad_head[i] += head_grad[i];
    }
  }
  HostLagrangianResult result;
  result.finite = sums.finite;
  if (!sums.finite) return result;
  result.indefinite = sums.indefinite;
  result.penalty = sums.penalty / static_cast<double>(B);
  result.loss = sums.state_loss / static_cast<double>(B * D) + p.mass_penalty * result.penalty;
  return result;
}

// The model's step of one block of rows (step below).
template <class T>
ATHLETES_LNN_TARGET bool step_block(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                    const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* x_next) {
  const std::int64_t B = p.rows, N = p.coordinates, D = 2 * N;
  Tape<T> tape;
  if (!forward(p, in, hidden, head, tape)) return false;
  const T dt = static_cast<T>(p.dt);
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t i = 0; i < N; ++i) {
      const T* x = in.x + b * D;
      const T v_next = x[N + i] + dt * static_cast<T>(tape.qdd[b * N + i]);
      x_next[b * D + i] = x[i] + dt * (p.integrator == Integrator::euler ? x[N + i] : v_next);
      x_next[b * D + N + i] = v_next;
    }
  return true;
}

// The step's reverse pass over one block of rows (step_backward below).
template <class T>
ATHLETES_LNN_TARGET bool step_backward_block(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                             const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* x_next_bar,
                                             const HostLagrangianInputAdjoints<T>& out) {
  const std::int64_t B = p.rows, N = p.coordinates, D = 2 * N;
  Tape<T> tape;
  forward_layers(p, in, hidden, head, tape);
  std::vector<double> qdd_bar(N);
  RowScratch scratch(p, hidden);
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  for (std::int64_t b = 0; b < B; ++b) {
    if (!row_terms(p, in, hidden, tape, b, scratch)) return false;  // the caller discards what was written
    // q' = q + dt v' (semi-implicit) or q + dt v (explicit), v' = v + dt q̈.
    const T* g = x_next_bar + b * D;
    T* xb = out.x_bar + b * D;
    for (std::int64_t i = 0; i < N; ++i) {
      const double q_bar = g[i], v_next_bar = g[N + i] + (p.integrator == Integrator::euler ? 0.0 : p.dt * q_bar);
      qdd_bar[i] = p.dt * v_next_bar;
      xb[i] = static_cast<T>(q_bar);
      xb[N + i] = static_cast<T>(p.integrator == Integrator::euler ? g[N + i] + p.dt * q_bar : v_next_bar);
    }
    row_backward<T>(p, in, hidden, tape, b, qdd_bar.data(), nullptr, dz_bar, t_bar, c_bar, out.curvatures_bar, out.jacobian_q_bar);
  }
  reverse_layers<T>(p, in, hidden, tape, std::move(dz_bar), t_bar, c_bar, /*parameters=*/false, nullptr, out.z_bar, out.tangents_bar);
  return true;
}

// Rows are independent in the model's step and its reverse pass: block by block, the tape of
// one block at a time (bounded memory, the passes from cache).
template <class T>
ATHLETES_LNN_TARGET bool step(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                              const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* x_next) {
  check_problem(p, hidden);
  check_fused(in);
  return for_each_block(p, in, hidden, [&](const HostLagrangianProblem& part, const HostLagrangianInputs<T>& rows, std::int64_t b0) {
    return step_block(part, rows, hidden, head, x_next + b0 * 2 * p.coordinates);
  });
}

template <class T>
ATHLETES_LNN_TARGET bool step_backward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                       const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* x_next_bar,
                                       const HostLagrangianInputAdjoints<T>& out) {
  check_problem(p, hidden);
  check_fused(in);
  return for_each_block(p, in, hidden, [&](const HostLagrangianProblem& part, const HostLagrangianInputs<T>& rows, std::int64_t b0) {
    return step_backward_block(part, rows, hidden, head, x_next_bar + b0 * 2 * p.coordinates, adjoints_from(p, out, b0));
  });
}

// One integrator stage over rows [0, p.rows) into `tape`: q̈ written, the counts and the
// penalty's Σ relu(−λ_min)² added to `sums` (its mean is the caller's).
template <class T>
ATHLETES_LNN_TARGET void accelerations_block(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                             const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* qdd, bool penalty,
                                             Tape<T>& tape, HostLagrangianStage& sums) {
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1;
  forward(p, in, hidden, head, tape, &sums.failed);
  sums.indefinite += tape.indefinite;
  for (std::int64_t i = 0; i < B * N; ++i) qdd[i] = static_cast<T>(tape.qdd[i]);
  if (penalty) {
    std::vector<double> eig, G(K * K);
    for (std::int64_t b = 0; b < B; ++b) {
      const double lambda = mass_penalty_row(tape.M.data() + b * N * N, N, 0.0, eig, G.data());
      if (lambda < 0) sums.penalty += lambda * lambda;  // false for NaN
    }
  }
}

// Kept for a backward (`record`), the whole batch's tape; otherwise block by block.
template <class T>
ATHLETES_LNN_TARGET HostLagrangianStage accelerations(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                                      const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* qdd,
                                                      bool penalty, std::unique_ptr<HostLagrangianStepRecord>* record) {
  check_problem(p, hidden, /*stage=*/true);
  HostLagrangianStage stage;
  if (record) {
    auto kept = std::make_unique<TapeRecord<T>>();
    accelerations_block(p, in, hidden, head, qdd, penalty, kept->tape, stage);
    *record = std::move(kept);
  } else {
    for_each_block(p, in, hidden, [&](const HostLagrangianProblem& part, const HostLagrangianInputs<T>& rows, std::int64_t b0) {
      Tape<T> tape;
      accelerations_block(part, rows, hidden, head, qdd + b0 * p.coordinates, penalty, tape, stage);
      return true;
    });
  }
  stage.penalty /= static_cast<double>(p.rows);
  return stage;
}

// A stage's reverse pass over rows [0, p.rows) of a batch of `total_rows` (the penalty's mean),
// from the kept tape or evaluating the forward again.
template <class T>
ATHLETES_LNN_TARGET void accelerations_backward_block(const HostLagrangianProblem& p, std::int64_t total_rows, const HostLagrangianInputs<T>& in,
                                                      const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* qdd_bar,
                                                      double penalty_bar, const HostLagrangianInputAdjoints<T>& out, T* grad_head,
                                                      const Tape<T>* kept) {
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1;
  Tape<T> evaluated;
  if (!kept) forward_layers(p, in, hidden, head, evaluated);  // and each row's terms in the loop below
  const Tape<T>& tape = kept ? *kept : evaluated;
  std::vector<double> row_qdd_bar(N), G(K * K), eig;
  RowScratch scratch(p, hidden);
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  const double weight = penalty_bar / static_cast<double>(total_rows);
  for (std::int64_t b = 0; b < B; ++b) {
    if (!kept && !row_terms(p, in, hidden, evaluated, b, scratch))  // as the forward left it: NaN
      std::fill(evaluated.qdd.begin() + b * N, evaluated.qdd.begin() + (b + 1) * N, std::numeric_limits<double>::quiet_NaN());
    // A failed row's q̈ is NaN: its adjoints come out NaN through the solve's.
    for (std::int64_t i = 0; i < N; ++i) row_qdd_bar[i] = qdd_bar[b * N + i];
    bool penalised = false;
    if (penalty_bar != 0) {
      std::fill(G.begin(), G.end(), 0.0);
      penalised = mass_penalty_row(tape.M.data() + b * N * N, N, weight, eig, G.data()) < 0;
    }
    row_backward<T>(p, in, hidden, tape, b, row_qdd_bar.data(), penalised ? G.data() : nullptr, dz_bar, t_bar, c_bar,
                    out.curvatures_bar, out.jacobian_q_bar, out.force_bar);
  }
  reverse_layers<T>(p, in, hidden, tape, std::move(dz_bar), t_bar, c_bar, /*parameters=*/grad_head != nullptr, grad_head, out.z_bar,
                    out.tangents_bar);
}

template <class T>
ATHLETES_LNN_TARGET void accelerations_backward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                                const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* qdd_bar,
                                                double penalty_bar, const HostLagrangianInputAdjoints<T>& out, T* grad_head,
                                                const HostLagrangianStepRecord* record) {
  check_problem(p, hidden, /*stage=*/true);
  if (const auto* kept = dynamic_cast<const TapeRecord<T>*>(record)) {
    accelerations_backward_block(p, p.rows, in, hidden, head, qdd_bar, penalty_bar, out, grad_head, &kept->tape);
    return;
  }
  for_each_block(p, in, hidden, [&](const HostLagrangianProblem& part, const HostLagrangianInputs<T>& rows, std::int64_t b0) {
    accelerations_backward_block(part, p.rows, rows, hidden, head, qdd_bar + b0 * p.coordinates, penalty_bar, adjoints_from(p, out, b0),
                                 grad_head, static_cast<const Tape<T>*>(nullptr));
    return true;
  });
}
