#pragma once
// Pendulum-v1 (gymnasium/envs/classic_control/pendulum.py), semi-implicit Euler, θ never wrapped.
// The model on raw doubles without torch (the environment, spec and Physics: pendulum.hpp).
#include <cstdint>

#include "environments/classic/model_types.hpp"
#include "environments/classic/scalar_math.hpp"

namespace athletes::classic::pendulum {

inline constexpr double kMaxSpeed = 8;
inline constexpr double kMaxTorque = 2.0;
inline constexpr double kDt = 0.05;
inline constexpr double kG = 10.0;
inline constexpr double kM = 1.0;
inline constexpr double kL = 1.0;

at::Tensor angle_normalize(const at::Tensor& x);

/// ((x + π) mod 2π) − π with the floored modulo of Python/NumPy.
inline double angle_normalize(double x) {
  // (The tensor overload, at::remainder, is pendulum.cpp's.)
  const double two_pi = 2 * M_PI;
  double m = std::fmod(x + M_PI, two_pi);
  if (m != 0 && m < 0) m += two_pi;
  return m - M_PI;
}

/// θ̈ of the equations of motion for a clipped torque u.
template <class T>
T acceleration(const T& th, const T& u) {
  return 3 * kG / (2 * kL) * sin(th) + 3.0 / (kM * kL * kL) * u;
}

/// Gymnasium's cost of a step from (θ, θ̇) with the clipped torque u (the reward is its negative).
template <class T>
T cost(const T& th, const T& thdot, const T& u) {
  return py_square(angle_normalize(th)) + 0.1 * py_square(thdot) + 0.001 * py_square(u);
}

/// One step with the clipped torque u: velocity first (clipped), then position with it.
template <class T>
void step(T& th, T& thdot, const T& u) {
  T newthdot = thdot + acceleration(th, u) * kDt;
  newthdot = clip(newthdot, -kMaxSpeed, kMaxSpeed);
  th = th + newthdot * kDt;
  thdot = newthdot;
}

struct State {
  double s[2];  // th, thdot
};

struct Dynamics : GeneralizedStateLayout<State, 2> {
  using State = pendulum::State;
  static constexpr int kStateSize = 2;
  static constexpr int kQ = 1;
  static constexpr int kObsSize = 3;
  static constexpr int kActionSize = 1;
  static constexpr bool kDiscrete = false;
  static constexpr std::int64_t kDefaultMaxSteps = 200;



  static void reset(Pcg64& rng, State& st) {
    st.s[0] = rng.uniform(-M_PI, M_PI);
    st.s[1] = rng.uniform(-1.0, 1.0);
  }

  static Outcome step(State& st, float action) {
    // np.clip keeps float32; NumPy 1.x then computes in float64.
    const float u32 = std::min(std::max(action, static_cast<float>(-kMaxTorque)), static_cast<float>(kMaxTorque));
    const double u = u32;
    const double c = cost(st.s[0], st.s[1], u);
    pendulum::step(st.s[0], st.s[1], u);
    return {-c, false};
  }

  static void observe(const State& st, float* obs) {
    obs[0] = static_cast<float>(std::cos(st.s[0]));
    obs[1] = static_cast<float>(std::sin(st.s[0]));
    obs[2] = static_cast<float>(st.s[1]);
  }
};


}  // namespace athletes::classic::pendulum
