#pragma once
// CartPole-v1 (gymnasium/envs/classic_control/cartpole.py), explicit Euler, float64 state.
// The model on raw doubles without torch (the environment, spec and Physics: cartpole.hpp).
#include <cstdint>

#include "environments/classic/model_types.hpp"
#include "environments/classic/scalar_math.hpp"

namespace athletes::classic::cartpole {

inline constexpr double kGravity = 9.8;
inline constexpr double kMassCart = 1.0;
inline constexpr double kMassPole = 0.1;
inline constexpr double kTotalMass = kMassPole + kMassCart;
inline constexpr double kLength = 0.5;  // half the pole's length
inline constexpr double kPoleMassLength = kMassPole * kLength;
inline constexpr double kForceMag = 10.0;
inline constexpr double kTau = 0.02;
inline constexpr double kThetaThreshold = 12 * 2 * M_PI / 360;
inline constexpr double kXThreshold = 2.4;

/// (ẍ, θ̈) of Gymnasium's equations, in its order of operations. T: double or at::Tensor.
template <class T>
void accelerations(const T& theta, const T& theta_dot, const T& force, T& xacc, T& thetaacc) {
  T costheta = cos(theta);
  T sintheta = sin(theta);
  T temp = (force + kPoleMassLength * (theta_dot * theta_dot) * sintheta) / kTotalMass;
  thetaacc = (kGravity * sintheta - costheta * temp) /
             (kLength * (4.0 / 3.0 - kMassPole * (costheta * costheta) / kTotalMass));
  xacc = temp - kPoleMassLength * thetaacc * costheta / kTotalMass;
}

/// One explicit-Euler step: positions move with the old velocities.
template <class T>
void step(T& x, T& x_dot, T& theta, T& theta_dot, const T& force) {
  T xacc, thetaacc;
  accelerations(theta, theta_dot, force, xacc, thetaacc);
  x = x + kTau * x_dot;
  x_dot = x_dot + kTau * xacc;
  theta = theta + kTau * theta_dot;
  theta_dot = theta_dot + kTau * thetaacc;
}

/// The termination rule: the cart beyond ±2.4 or the pole beyond ±12°.
template <class T>
auto out_of_bounds(const T& x, const T& theta) {
  return either(either(x < -kXThreshold, x > kXThreshold), either(theta < -kThetaThreshold, theta > kThetaThreshold));
}

struct Dynamics {
  static constexpr int kStateSize = 4;
  static constexpr int kQ = 2;
  static constexpr int kObsSize = 4;
  static constexpr int kActionSize = 1;
  static constexpr bool kDiscrete = true;
  static constexpr std::int64_t kDefaultMaxSteps = 500;

  struct State {
    double s[4];                  // x, x_dot, theta, theta_dot (Gymnasium's order)
    bool terminated_before;       // Gymnasium's steps_beyond_terminated is not None
  };


  static void reset(Pcg64& rng, State& st) {
    for (double& v : st.s) v = rng.uniform(-0.05, 0.05);
    st.terminated_before = false;
  }

  static Outcome step(State& st, std::int64_t action) {
    double force = action == 1 ? kForceMag : -kForceMag;
    cartpole::step(st.s[0], st.s[1], st.s[2], st.s[3], force);
    const bool terminated = out_of_bounds(st.s[0], st.s[2]);
    double reward = 1.0;
    if (terminated) {
      if (st.terminated_before) reward = 0.0;  // stepping on after termination pays nothing
      st.terminated_before = true;
    }
    return {reward, terminated};
  }

  static void observe(const State& st, float* obs) {
    for (int k = 0; k < 4; ++k) obs[k] = static_cast<float>(st.s[k]);
  }
  static void to_generalized(const State& st, double* x) {
    x[0] = st.s[0];
    x[1] = st.s[2];
    x[2] = st.s[1];
    x[3] = st.s[3];
  }
  static void from_generalized(const double* x, State& st) {
    st.s[0] = x[0];
    st.s[2] = x[1];
    st.s[1] = x[2];
    st.s[3] = x[3];  // terminated_before is episode bookkeeping: only reset() clears it
  }
};


}  // namespace athletes::classic::cartpole
