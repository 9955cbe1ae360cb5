// Hopper-v4 / -v5 (gymnasium/envs/mujoco/hopper_v4.py, _v5.py): hop forward without falling.
// obs = qpos[1:] (rootx excluded by default), clip(qvel, -10, 10); the state keeps rootx.
#include <ATen/ATen.h>

#include <cmath>
#include <stdexcept>

#include "athletes/registry.hpp"
#include "environments/mujoco/mujoco_environment.hpp"

namespace athletes::mujoco {
namespace {

constexpr int kQ = 6;

/// An open interval: Gymnasium's health checks are strict (lo < v < hi).
struct Range {
  double low = 0;
  double high = 0;
};

struct HopperRules {
  GymnasiumVersion version;
  int frame_skip;
  double forward_reward_weight, ctrl_cost_weight, healthy_reward;
  bool terminate_when_unhealthy;
  Range healthy_state, healthy_z, healthy_angle;
  double reset_noise_scale;
  bool exclude_current_positions;
};

inline bool inside(double v, const Range& r) { return r.low < v && v < r.high; }
inline at::Tensor inside(const at::Tensor& v, const Range& r) { return at::logical_and(v > r.low, v < r.high); }
inline bool all_of(bool a, bool b) { return a && b; }
inline at::Tensor all_of(const at::Tensor& a, const at::Tensor& b) { return at::logical_and(a, b); }

/// is_healthy on (qpos, qvel), qvel unclipped: every entry of state_vector()[2:] inside the state
/// range, the torso height qpos[1] inside the z range, its pitch qpos[2] inside the angle range.
/// `col(k)` is entry k of (qpos, qvel); for doubles and tensors alike.
template <class Column>
auto healthy(const HopperRules& r, Column&& col) {
  auto ok = all_of(inside(col(1), r.healthy_z), inside(col(2), r.healthy_angle));
  for (int k = 2; k < 2 * kQ; ++k) ok = all_of(ok, inside(col(k), r.healthy_state));
  return ok;
}

class HopperTask final : public Task {
 public:
  explicit HopperTask(HopperRules rules) : r_(rules) {}
  std::string model() const override { return "hopper.xml"; }
  int frame_skip() const override { return r_.frame_skip; }
  // A slide along an infinite flat floor: the dynamics, the health check (state_vector()[2:], the
  // height, the pitch) and the forward reward ((x' − x)/dt) do not depend on where along it.
  std::vector<std::string> invariant_joints() const override { return {"rootx"}; }
  EnvironmentSpec gymnasium_spec() const override {
    EnvironmentSpec s;
    s.id = r_.version == GymnasiumVersion::v4 ? "Hopper-v4" : "Hopper-v5";
    const int n = observation_size();
    s.observation_space = Space::box(std::vector<double>(n, -HUGE_VAL), std::vector<double>(n, HUGE_VAL));
    const char* q[kQ] = {"rootx", "rootz", "rooty", "thigh", "leg", "foot"};
    for (int k = first_position(); k < kQ; ++k) s.observation_names.push_back(q[k]);
    for (int k = 0; k < kQ; ++k) s.observation_names.push_back(std::string(q[k]) + "_dot");
    s.reward_threshold = 3800.0;
    return s;
  }
  void reset(classic::Pcg64& rng, const double* init_qpos, double* qpos, double* qvel, int nq, int nv) const override {
    reset_with_uniform_noise(rng, r_.reset_noise_scale, init_qpos, qpos, qvel, nq, nv);
  }
  void observe(const double* qpos, const double* qvel, float* obs) const override {
    int o = 0;
    for (int k = first_position(); k < kQ; ++k) obs[o++] = static_cast<float>(qpos[k]);
    for (int k = 0; k < kQ; ++k) obs[o++] = static_cast<float>(std::min(std::max(qvel[k], -10.0), 10.0));
  }
  Outcome outcome(const double* qpos_before, const double* qpos, const double* qvel, const float* action,
                  double dt) const override {
    const double x_velocity = (qpos[0] - qpos_before[0]) / dt;
    // control_cost: NumPy squares and sums the float32 action in float32; the weight (a Python
    // float) times that float32 scalar is a float64.
    float sum_of_squares = 0;
    for (int k = 0; k < 3; ++k) sum_of_squares += action[k] * action[k];
    const double ctrl_cost = r_.ctrl_cost_weight * static_cast<double>(sum_of_squares);
    const bool is_healthy = healthy(r_, [&](int k) { return k < kQ ? qpos[k] : qvel[k - kQ]; });
    const double forward_reward = r_.forward_reward_weight * x_velocity;
    const double reward = forward_reward + healthy_reward(is_healthy) - ctrl_cost;
    return {reward, r_.terminate_when_unhealthy && !is_healthy};
  }

  at::Tensor observe(const at::Tensor& x) const override {
    return at::cat({x.narrow(1, first_position(), kQ - first_position()), x.narrow(1, kQ, kQ).clamp(-10, 10)}, 1);
  }
  at::Tensor terminated(const at::Tensor& x) const override {
    if (!r_.terminate_when_unhealthy) return at::zeros({x.size(0)}, x.options().dtype(at::kBool));
    return at::logical_not(healthy_tensor(x));
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next, double dt) const override {
    const at::Tensor forward = r_.forward_reward_weight * (x_next.select(1, 0) - x.select(1, 0)) / dt;
    const at::Tensor h = healthy_tensor(x_next).to(x.scalar_type());
    const at::Tensor healthy_part = r_.version == GymnasiumVersion::v4 && r_.terminate_when_unhealthy
                                        ? at::full_like(h, r_.healthy_reward)
                                        : h * r_.healthy_reward;
    return forward + healthy_part - r_.ctrl_cost_weight * u.to(x.scalar_type()).square().sum(1);
  }

 private:
  int first_position() const { return r_.exclude_current_positions ? 1 : 0; }
  int observation_size() const { return 2 * kQ - first_position(); }
  double healthy_reward(bool is_healthy) const {
    // v4: float(is_healthy or terminate_when_unhealthy) * w, so the terminal step is rewarded too;
    // v5: is_healthy * w.
    if (r_.version == GymnasiumVersion::v4) return (is_healthy || r_.terminate_when_unhealthy) ? r_.healthy_reward : 0.0;
    return is_healthy ? r_.healthy_reward : 0.0;
  }
  at::Tensor healthy_tensor(const at::Tensor& x) const {
    return healthy(r_, [&](int k) { return x.select(1, k); });
  }

  HopperRules r_;
};

// Registered twice: the name (-v4 or -v5) chooses the healthy-reward rule.
template <GymnasiumVersion Version>
class Hopper final : public MujocoEnvironment {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 1048576> num_envs = 1;
    std::optional<std::int64_t> max_episode_steps;  // default 1000 (the registration); 0: no limit
    ObservationLayout observation = ObservationLayout::gymnasium;
    bool autoreset = true;
    config::Bounded<std::int64_t, 1, 256> threads = 1;  // sub-environments stepped in parallel
    config::Bounded<std::int64_t, 1, 1000> frame_skip = 4;
    // Gymnasium's keyword arguments, with its defaults.
    double forward_reward_weight = 1.0;
    double ctrl_cost_weight = 1e-3;
    double healthy_reward = 1.0;
    bool terminate_when_unhealthy = true;
    Range healthy_state_range = {-100.0, 100.0};
    Range healthy_z_range = {0.7, HUGE_VAL};
    Range healthy_angle_range = {-0.2, 0.2};
    config::Bounded<double, 0.0, 1.0> reset_noise_scale = 5e-3;
    bool exclude_current_positions_from_observation = true;
    std::string model;  // another MJCF file with the same joints (empty: the shipped model)
  };
  Hopper(const Config& c, BuildContext&)
      : MujocoEnvironment(std::make_shared<const HopperTask>(rules(c)),
                          {c.num_envs, c.max_episode_steps, c.observation, c.autoreset, c.threads, c.model}) {}

 private:
  static HopperRules rules(const Config& c) {
    for (const auto& [name, r] : {std::pair{"healthy_state_range", c.healthy_state_range},
                                  std::pair{"healthy_z_range", c.healthy_z_range},
                                  std::pair{"healthy_angle_range", c.healthy_angle_range}})
      if (!(r.low < r.high))
        throw std::invalid_argument(std::string(name) + ": low must be below high (got " + std::to_string(r.low) + ", " +
                                    std::to_string(r.high) + ")");
    return {Version,
            static_cast<int>(c.frame_skip.value),
            c.forward_reward_weight,
            c.ctrl_cost_weight,
            c.healthy_reward,
            c.terminate_when_unhealthy,
            c.healthy_state_range,
            c.healthy_z_range,
            c.healthy_angle_range,
            c.reset_noise_scale,
            c.exclude_current_positions_from_observation};
  }
};

}  // namespace

ATHLETES_REGISTER(Environment, Hopper<GymnasiumVersion::v4>, "Hopper-v4");
ATHLETES_REGISTER(Environment, Hopper<GymnasiumVersion::v5>, "Hopper-v5");

}  // namespace athletes::mujoco
