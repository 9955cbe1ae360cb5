// The model's step and its reverse pass to the network input's jet and x (dreaming's backward),
// and an integrator stage's q̈ with its reverse pass (also to the parameters: RK4's fit), built
// from the fit's passes (host_lagrangian_passes.hpp).
#include "worlds/lnn/host_lagrangian_fit.hpp"
#include "worlds/lnn/host_lagrangian_passes.hpp"

namespace athletes {

using namespace host_lagrangian;

template <class T>
bool host_lagrangian_step(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                          const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* x_next) {
  check_problem(p, hidden);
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

template <class T>
bool host_lagrangian_step_backward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                   const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* x_next_bar,
                                   const HostLagrangianInputAdjoints<T>& out) {
  check_problem(p, hidden);
  const std::int64_t B = p.rows, N = p.coordinates, D = 2 * N;
  Tape<T> tape;
  if (!forward(p, in, hidden, head, tape)) return false;
  std::vector<double> qdd_bar(N);
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  for (std::int64_t b = 0; b < B; ++b) {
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

namespace {

template <class T>
struct TapeRecord final : HostLagrangianStepRecord {
  Tape<T> tape;
};

}  // namespace

template <class T>
HostLagrangianStage host_lagrangian_accelerations(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                                  const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* qdd,
                                                  bool penalty, std::unique_ptr<HostLagrangianStepRecord>* record) {
  check_problem(p, hidden, /*stage=*/true);
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1;
  auto kept = std::make_unique<TapeRecord<T>>();
  Tape<T>& tape = kept->tape;
  HostLagrangianStage stage;
  forward(p, in, hidden, head, tape, &stage.failed);
  stage.indefinite = tape.indefinite;
  for (std::int64_t i = 0; i < B * N; ++i) qdd[i] = static_cast<T>(tape.qdd[i]);
  if (penalty) {
    std::vector<double> eig, G(K * K);
    for (std::int64_t b = 0; b < B; ++b) {
      const double lambda = mass_penalty_row(tape.M.data() + b * N * N, N, 0.0, eig, G.data());
      if (lambda < 0) stage.penalty += lambda * lambda;  // false for NaN
    }
    stage.penalty /= static_cast<double>(B);
  }
  if (record) *record = std::move(kept);
  return stage;
}

template <class T>
void host_lagrangian_accelerations_backward(const HostLagrangianProblem& p, const HostLagrangianInputs<T>& in,
                                            const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* qdd_bar,
                                            double penalty_bar, const HostLagrangianInputAdjoints<T>& out, T* grad_head,
                                            const HostLagrangianStepRecord* record) {
  check_problem(p, hidden, /*stage=*/true);
  const std::int64_t B = p.rows, N = p.coordinates, K = N + 1;
  Tape<T> evaluated;
  const auto* kept = dynamic_cast<const TapeRecord<T>*>(record);
  std::int64_t failed = 0;
  if (!kept) forward(p, in, hidden, head, evaluated, &failed);
  const Tape<T>& tape = kept ? kept->tape : evaluated;
  std::vector<double> row_qdd_bar(N), G(K * K), eig;
  RowAdjoints<T> adjoints(p, hidden);
  auto& [dz_bar, t_bar, c_bar] = adjoints;
  const double weight = penalty_bar / static_cast<double>(B);
  for (std::int64_t b = 0; b < B; ++b) {
    // A failed row's q̈ is NaN: its adjoints come out NaN through the solve's.
    for (std::int64_t i = 0; i < N; ++i) row_qdd_bar[i] = qdd_bar[b * N + i];
    bool penalised = false;
    if (penalty_bar != 0) {
      std::fill(G.begin(), G.end(), 0.0);
      penalised = mass_penalty_row(tape.M.data() + b * N * N, N, weight, eig, G.data()) < 0;
    }
    row_backward<T>(p, in, hidden, tape, b, row_qdd_bar.data(), penalised ? G.data() : nullptr, dz_bar, t_bar, c_bar,
                    out.curvatures_bar, out.jacobian_q_bar);
  }
  reverse_layers<T>(p, in, hidden, tape, std::move(dz_bar), t_bar, c_bar, /*parameters=*/grad_head != nullptr, grad_head, out.z_bar,
                    out.tangents_bar);
}

template bool host_lagrangian_step<float>(const HostLagrangianProblem&, const HostLagrangianInputs<float>&,
                                          const std::vector<HostLagrangianLayer<float>>&, const float*, float*);
template bool host_lagrangian_step<double>(const HostLagrangianProblem&, const HostLagrangianInputs<double>&,
                                           const std::vector<HostLagrangianLayer<double>>&, const double*, double*);
template bool host_lagrangian_step_backward<float>(const HostLagrangianProblem&, const HostLagrangianInputs<float>&,
                                                   const std::vector<HostLagrangianLayer<float>>&, const float*, const float*,
                                                   const HostLagrangianInputAdjoints<float>&);
template bool host_lagrangian_step_backward<double>(const HostLagrangianProblem&, const HostLagrangianInputs<double>&,
                                                    const std::vector<HostLagrangianLayer<double>>&, const double*, const double*,
                                                    const HostLagrangianInputAdjoints<double>&);

template HostLagrangianStage host_lagrangian_accelerations<float>(const HostLagrangianProblem&, const HostLagrangianInputs<float>&,
                                                           const std::vector<HostLagrangianLayer<float>>&, const float*, float*, bool,
                                                           std::unique_ptr<HostLagrangianStepRecord>*);
template void host_lagrangian_accelerations_backward<float>(const HostLagrangianProblem&, const HostLagrangianInputs<float>&,
                                                         const std::vector<HostLagrangianLayer<float>>&, const float*, const float*, double,
                                                         const HostLagrangianInputAdjoints<float>&, float*, const HostLagrangianStepRecord*);
template HostLagrangianStage host_lagrangian_accelerations<double>(const HostLagrangianProblem&, const HostLagrangianInputs<double>&,
                                                           const std::vector<HostLagrangianLayer<double>>&, const double*, double*, bool,
                                                           std::unique_ptr<HostLagrangianStepRecord>*);
template void host_lagrangian_accelerations_backward<double>(const HostLagrangianProblem&, const HostLagrangianInputs<double>&,
                                                         const std::vector<HostLagrangianLayer<double>>&, const double*, const double*, double,
                                                         const HostLagrangianInputAdjoints<double>&, double*, const HostLagrangianStepRecord*);

}  // namespace athletes
