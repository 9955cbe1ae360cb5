#pragma once
// One step of the second-order system q̈ = a(q, q̇) with a chosen scheme. A world model stepped
// with another scheme than its simulator cannot match it even with perfect physics (on the true
// pendulum at dt 0.02 over 1000 steps: explicit Euler drifts the energy by ~100%, semi-implicit
// Euler 0.7%, RK4 1e-7), so each model defaults to its environment's scheme.
#include <ATen/ATen.h>

#include "athletes/physics.hpp"

namespace athletes {

/// x [B, 2N]; accel(x_stage) -> q̈ [B, N] (LNNc in full mode evaluates the actor there too).
template <class Acceleration>
at::Tensor integrate(const at::Tensor& x, double dt, Integrator scheme, Acceleration&& accel) {
  const std::int64_t N = x.size(1) / 2;
  const at::Tensor q = x.narrow(1, 0, N), v = x.narrow(1, N, N);
  switch (scheme) {
    case Integrator::euler: {
      const at::Tensor a = accel(x);
      return at::cat({q + dt * v, v + dt * a}, 1);
    }
    case Integrator::semi_implicit_euler: {
      const at::Tensor v_next = v + dt * accel(x);
      return at::cat({q + dt * v_next, v_next}, 1);
    }
    case Integrator::rk4: {
      auto derivative = [&](const at::Tensor& s) { return at::cat({s.narrow(1, N, N), accel(s)}, 1); };
      const at::Tensor k1 = derivative(x);
      const at::Tensor k2 = derivative(x + 0.5 * dt * k1);
      const at::Tensor k3 = derivative(x + 0.5 * dt * k2);
      const at::Tensor k4 = derivative(x + dt * k3);
      return x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  return x;
}

}  // namespace athletes
