#include "worlds/lnn/host_lagrangian_fit.hpp"

#include "worlds/lnn/host_lagrangian_passes.hpp"

namespace athletes {

using namespace host_lagrangian;

template <class T>
HostLagrangianResult host_lagrangian_fit(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                         const std::vector<HostLagrangianLayer<T>>& hidden, const T* head,
                                         T* grad_head) {
  check_problem(p, hidden);
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1, D = 2 * N;
  const T dt = static_cast<T>(p.dt);
  HostLagrangianResult result;
  Tape<T> tape;
  if (!forward(p, in, hidden, head, tape)) {
    result.finite = false;
    return result;
  }
  result.indefinite = tape.indefinite;

  // ---- per row: the prediction, the loss and its adjoint, the mass penalty ----
  using R = double;
  std::vector<R> qdd_bar(N), penalty_G(K * K), eig;
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  const double count = static_cast<double>(B * D);
  double state_loss = 0, penalty = 0;
  for (std::int64_t b = 0; b < B; ++b) {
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
          result.finite = false;
          return result;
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
      const R lambda = mass_penalty_row(tape.M.data() + b * N * N, N, p.mass_penalty / static_cast<R>(B), eig, penalty_G.data());
      if (!std::isfinite(lambda)) {
        result.finite = false;
        return result;
      }
      if (lambda < 0) {
        penalty += lambda * lambda;
        penalised = true;
      }
    }
    row_backward<T>(p, in, hidden, tape, b, qdd_bar.data(), penalised ? penalty_G.data() : nullptr, dz_bar, t_bar, c_bar, nullptr,
                 nullptr);
  }
  result.penalty = penalty / static_cast<double>(B);
  result.loss = state_loss / count + p.mass_penalty * result.penalty;
  reverse_layers<T>(p, in, hidden, tape, std::move(dz_bar), t_bar, c_bar, /*parameters=*/true, grad_head, nullptr, nullptr);
  return result;
}


template HostLagrangianResult host_lagrangian_fit<float>(const HostLagrangianProblem&, const HostLagrangianInputs<float>&,
                                                         const std::vector<HostLagrangianLayer<float>>&, const float*, float*);
template HostLagrangianResult host_lagrangian_fit<double>(const HostLagrangianProblem&, const HostLagrangianInputs<double>&,
                                                          const std::vector<HostLagrangianLayer<double>>&, const double*,
                                                          double*);

}  // namespace athletes
