// The model's step and its reverse pass to the network input's jet and x (dreaming's backward),
// built from the fit's passes (host_lagrangian_passes.hpp).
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
  const std::int64_t B = p.rows, F = p.features, N = p.coordinates, K = N + 1, D = 2 * N;
  const std::size_t layers = hidden.size();
  Tape<T> tape;
  if (!forward(p, in, hidden, head, tape)) return false;
  std::vector<double> qdd_bar(N);
  Buffer<T> dz_bar(B * F, T(0));
  std::vector<Buffer<T>> t_bar(layers), c_bar(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    t_bar[l].resize(B * K * hidden[l].out);  // every row's written by row_backward
    c_bar[l].resize(B * hidden[l].out);
  }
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

}  // namespace athletes
