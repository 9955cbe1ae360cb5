#include "worlds/lnn/euler_lagrange.hpp"

#include <ATen/ATen.h>

#include "athletes/numerics/batched_matmul.hpp"

namespace athletes {

LagrangianTerms lagrangian_terms(const Derivatives& d, std::int64_t N) {
  const at::Tensor& H = d.hessian;
  return {d.gradient.narrow(1, 0, N), H.narrow(1, N, N).narrow(2, N, N), H.narrow(1, N, N).narrow(2, 0, N)};
}

LagrangianTerms lagrangian_terms(const Jet& L, std::int64_t N) {
  return lagrangian_terms(Derivatives{L.jacobian.select(1, 0), L.hessian_or_zeros().select(1, 0)}, N);
}

at::Tensor euler_lagrange_directions(const at::Tensor& x) {
  const std::int64_t B = x.size(0), N = x.size(1) / 2;
  at::Tensor U = at::zeros({B, 2 * N, N + 1}, x.options());
  U.narrow(1, N, N).narrow(2, 0, N).copy_(at::eye(N, x.options()).expand({B, N, N}));
  U.narrow(1, 0, N).select(2, N).copy_(x.narrow(1, N, N));
  return U;
}

LagrangianTerms lagrangian_terms_directional(const Derivatives& d, std::int64_t N) {
  const at::Tensor& H = d.hessian;  // [B, N + 1, N + 1]
  LagrangianTerms t;
  t.grad_q = d.gradient.narrow(1, 0, N);
  t.mass = H.narrow(1, 0, N).narrow(2, 0, N);
  t.coupling_velocity = H.narrow(1, 0, N).select(2, N);  // ∂²L/∂q̇∂q · q̇
  return t;
}

at::Tensor euler_lagrange_accelerations(const LagrangianTerms& t, const at::Tensor& qdot, const at::Tensor& force,
                                        double mass_regularizer) {
  const std::int64_t N = qdot.size(1);
  const at::Tensor coupling_velocity =
      t.coupling.defined() ? batched_matmul(t.coupling, qdot.unsqueeze(2)).squeeze(2) : t.coupling_velocity;
  at::Tensor rhs = t.grad_q - coupling_velocity;
  if (force.defined()) rhs = rhs + force;
  at::Tensor M = t.mass;
  if (mass_regularizer != 0) M = M + mass_regularizer * at::eye(N, M.options());
  if (N == 1) return rhs / M.select(2, 0);  // the 1×1 solve
  // check_errors off: a singular M gives non-finite rows, which the caller detects and counts.
  return std::get<0>(at::linalg_solve_ex(M, rhs.unsqueeze(2), true, false)).squeeze(2);
}

}  // namespace athletes
