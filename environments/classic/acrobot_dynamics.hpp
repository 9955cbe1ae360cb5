#pragma once
// Acrobot-v1 (gymnasium/envs/classic_control/acrobot.py): book dynamics, one RK4 step of 0.2 s,
// then angles wrapped to [-π, π] and velocities clipped. The state is float32 right after reset.
// The model on raw doubles without torch (the environment, spec and Physics: acrobot.hpp).
#include <array>

#include <cstdint>

#include "environments/classic/model_types.hpp"
#include "environments/classic/scalar_math.hpp"

namespace athletes::classic::acrobot {

inline constexpr double kDt = 0.2;
inline constexpr double kL1 = 1.0;
inline constexpr double kM1 = 1.0;
inline constexpr double kM2 = 1.0;
inline constexpr double kLc1 = 0.5;
inline constexpr double kLc2 = 0.5;
inline constexpr double kI1 = 1.0;
inline constexpr double kI2 = 1.0;
inline constexpr double kG = 9.8;
inline constexpr double kMaxVel1 = 4 * M_PI;
inline constexpr double kMaxVel2 = 9 * M_PI;
inline constexpr double kTorques[3] = {-1.0, 0.0, +1.0};

/// _dsdt: (θ̈1, θ̈2) for torque a, in Gymnasium's order of operations.
template <class T>
void accelerations(const T& theta1, const T& theta2, const T& dtheta1, const T& dtheta2, const T& a, T& ddtheta1,
                   T& ddtheta2) {
  const double m1 = kM1, m2 = kM2, l1 = kL1, lc1 = kLc1, lc2 = kLc2, I1 = kI1, I2 = kI2, g = kG;
  T d1 = m1 * (lc1 * lc1) + m2 * ((l1 * l1) + (lc2 * lc2) + 2 * l1 * lc2 * cos(theta2)) + I1 + I2;
  T d2 = m2 * ((lc2 * lc2) + l1 * lc2 * cos(theta2)) + I2;
  T phi2 = m2 * lc2 * g * cos(theta1 + theta2 - M_PI / 2.0);
  T phi1 = -m2 * l1 * lc2 * py_square(dtheta2) * sin(theta2) - 2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin(theta2) +
           (m1 * lc1 + m2 * l1) * g * cos(theta1 - M_PI / 2) + phi2;
  ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * py_square(dtheta1) * sin(theta2) - phi2) /
             (m2 * (lc2 * lc2) + I2 - py_square(d2) / d1);
  ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
}

/// The derivative of y = (θ1, θ2, θ̇1, θ̇2) under a constant torque.
template <class T>
std::array<T, 4> derivative(const std::array<T, 4>& y, const T& a) {
  T dd1, dd2;
  accelerations(y[0], y[1], y[2], y[3], a, dd1, dd2);
  return {y[2], y[3], dd1, dd2};
}

/// Gymnasium's rk4 over t = [0, dt]: one classical step, summed left to right.
template <class T>
void rk4_step(std::array<T, 4>& y0, const T& a) {
  const double dt = kDt - 0.0;
  const double dt2 = dt / 2.0;
  auto k1 = derivative(y0, a);
  std::array<T, 4> y;
  for (int k = 0; k < 4; ++k) y[k] = y0[k] + dt2 * k1[k];
  auto k2 = derivative(y, a);
  for (int k = 0; k < 4; ++k) y[k] = y0[k] + dt2 * k2[k];
  auto k3 = derivative(y, a);
  for (int k = 0; k < 4; ++k) y[k] = y0[k] + dt * k3[k];
  auto k4 = derivative(y, a);
  const double h6 = dt / 6.0;
  for (int k = 0; k < 4; ++k) y0[k] = y0[k] + h6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
}

inline double wrap(double x, double m, double M) {
  const double diff = M - m;
  while (x > M) x = x - diff;
  while (x < m) x = x + diff;
  return x;
}

struct State {
  double s[4];  // theta1, theta2, dtheta1, dtheta2
};

struct Dynamics : GeneralizedStateLayout<State, 4> {
  using State = acrobot::State;
  static constexpr int kStateSize = 4;
  static constexpr int kQ = 2;
  static constexpr int kObsSize = 6;
  static constexpr int kActionSize = 1;
  static constexpr bool kDiscrete = true;
  static constexpr std::int64_t kDefaultMaxSteps = 500;



  static void reset(Pcg64& rng, State& st) {
    for (double& v : st.s) v = static_cast<float>(rng.uniform(-0.1, 0.1));  // .astype(np.float32)
  }

  static Outcome step(State& st, std::int64_t action) {
    const double torque = kTorques[action];
    std::array<double, 4> y{st.s[0], st.s[1], st.s[2], st.s[3]};
    rk4_step(y, torque);
    st.s[0] = wrap(y[0], -M_PI, M_PI);
    st.s[1] = wrap(y[1], -M_PI, M_PI);
    st.s[2] = clip(y[2], -kMaxVel1, kMaxVel1);
    st.s[3] = clip(y[3], -kMaxVel2, kMaxVel2);
    const bool terminated = -std::cos(st.s[0]) - std::cos(st.s[1] + st.s[0]) > 1.0;
    return {terminated ? 0.0 : -1.0, terminated};
  }

  static void observe(const State& st, float* obs) {
    obs[0] = static_cast<float>(std::cos(st.s[0]));
    obs[1] = static_cast<float>(std::sin(st.s[0]));
    obs[2] = static_cast<float>(std::cos(st.s[1]));
    obs[3] = static_cast<float>(std::sin(st.s[1]));
    obs[4] = static_cast<float>(st.s[2]);
    obs[5] = static_cast<float>(st.s[3]);
  }
};


}  // namespace athletes::classic::acrobot
