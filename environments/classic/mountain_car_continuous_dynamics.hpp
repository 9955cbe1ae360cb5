#pragma once
// MountainCarContinuous-v0 (gymnasium/envs/classic_control/continuous_mountain_car.py).
// Float64 arithmetic (NumPy 1.x), the state stored as float32 after every step.
// The model on raw doubles without torch (the environment, spec and Physics: mountain_car_continuous.hpp).
#include <cstdint>

#include "environments/classic/model_types.hpp"
#include "environments/classic/scalar_math.hpp"

namespace athletes::classic::mountain_car_continuous {

inline constexpr double kMinAction = -1.0;
inline constexpr double kMaxAction = 1.0;
inline constexpr double kMinPosition = -1.2;
inline constexpr double kMaxPosition = 0.6;
inline constexpr double kMaxSpeed = 0.07;
inline constexpr double kGoalPosition = 0.45;
inline constexpr double kGoalVelocity = 0.0;
inline constexpr double kPower = 0.0015;

/// The velocity change of one step under a clipped force.
template <class T>
T acceleration(const T& position, const T& force) {
  return force * kPower - 0.0025 * cos(3 * position);
}

struct State {
  double s[2];  // position, velocity
};

struct Dynamics : GeneralizedStateLayout<State, 2> {
  using State = mountain_car_continuous::State;
  static constexpr int kStateSize = 2;
  static constexpr int kQ = 1;
  static constexpr int kObsSize = 2;
  static constexpr int kActionSize = 1;
  static constexpr bool kDiscrete = false;
  static constexpr std::int64_t kDefaultMaxSteps = 999;



  static void reset(Pcg64& rng, State& st) {
    st.s[0] = rng.uniform(-0.6, -0.4);
    st.s[1] = 0;
  }

  static Outcome step(State& st, float action) {
    double position = st.s[0], velocity = st.s[1];
    const double a = action;
    const double force = std::min(std::max(a, kMinAction), kMaxAction);
    velocity += acceleration(position, force);
    if (velocity > kMaxSpeed) velocity = kMaxSpeed;
    if (velocity < -kMaxSpeed) velocity = -kMaxSpeed;
    position += velocity;
    if (position > kMaxPosition) position = kMaxPosition;
    if (position < kMinPosition) position = kMinPosition;
    if (position == kMinPosition && velocity < 0) velocity = 0;
    const bool terminated = position >= kGoalPosition && velocity >= kGoalVelocity;
    double reward = terminated ? 100.0 : 0.0;
    reward -= (a * a) * 0.1;  // math.pow(action[0], 2): the raw, unclipped action
    st.s[0] = static_cast<float>(position);
    st.s[1] = static_cast<float>(velocity);
    return {reward, terminated};
  }

  static void observe(const State& st, float* obs) {
    obs[0] = static_cast<float>(st.s[0]);
    obs[1] = static_cast<float>(st.s[1]);
  }
};


}  // namespace athletes::classic::mountain_car_continuous
