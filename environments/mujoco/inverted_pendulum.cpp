// InvertedPendulum-v4 / -v5 (gymnasium/envs/mujoco/inverted_pendulum_v4.py, _v5.py): keep the
// pole within 0.2 rad of upright by pushing the cart. obs = (qpos, qvel).
#include <ATen/ATen.h>

#include <cmath>

#include "athletes/registry.hpp"
#include "environments/mujoco/mujoco_environment.hpp"

namespace athletes::mujoco {
namespace {

struct InvertedPendulumRules {
  GymnasiumVersion version;
  int frame_skip;
  double reset_noise_scale;
};

class InvertedPendulumTask final : public Task {
 public:
  explicit InvertedPendulumTask(InvertedPendulumRules rules) : r_(rules) {}
  std::string model() const override { return "inverted_pendulum.xml"; }
  CameraConfig camera() const override { return {.track_body = 0, .distance = 2.04}; }  // Gymnasium's, v4 and v5
  int frame_skip() const override { return r_.frame_skip; }
  EnvironmentSpec gymnasium_spec() const override {
    EnvironmentSpec s;
    s.id = r_.version == GymnasiumVersion::v4 ? "InvertedPendulum-v4" : "InvertedPendulum-v5";
    s.observation_space = Space::box(std::vector<double>(4, -HUGE_VAL), std::vector<double>(4, HUGE_VAL));
    s.observation_names = {"slider", "hinge", "slider_dot", "hinge_dot"};
    s.reward_threshold = 950.0;
    return s;
  }
  void reset(classic::Pcg64& rng, const double* init_qpos, double* qpos, double* qvel, int nq, int nv) const override {
    reset_with_uniform_noise(rng, r_.reset_noise_scale, init_qpos, qpos, qvel, nq, nv);
  }
  void observe(const double* qpos, const double* qvel, float* obs) const override {
    obs[0] = static_cast<float>(qpos[0]);
    obs[1] = static_cast<float>(qpos[1]);
    obs[2] = static_cast<float>(qvel[0]);
    obs[3] = static_cast<float>(qvel[1]);
  }
  Outcome outcome(const double*, const double* qpos, const double* qvel, const float*, double) const override {
    // terminated = not isfinite(obs).all() or |obs[1]| > 0.2 (on the float64 observation).
    const bool finite = std::isfinite(qpos[0]) && std::isfinite(qpos[1]) && std::isfinite(qvel[0]) && std::isfinite(qvel[1]);
    const bool terminated = !finite || std::abs(qpos[1]) > 0.2;
    // v4 rewards every step 1, the terminal one too; v5 gives int(not terminated).
    const double reward = r_.version == GymnasiumVersion::v4 ? 1.0 : (terminated ? 0.0 : 1.0);
    return {reward, terminated};
  }
  at::Tensor observe(const at::Tensor& x) const override { return x.clone(); }
  at::Tensor terminated(const at::Tensor& x) const override {
    return at::logical_or(at::logical_not(at::isfinite(x).all(1)), x.select(1, 1).abs() > 0.2);
  }
  at::Tensor reward(const at::Tensor& x, const at::Tensor&, const at::Tensor& x_next, double) const override {
    if (r_.version == GymnasiumVersion::v4) return at::ones({x.size(0)}, x.options());
    return 1.0 - terminated(x_next).to(x.scalar_type());
  }

 private:
  InvertedPendulumRules r_;
};

// Registered twice: the name (-v4 or -v5) chooses the reward rule.
template <GymnasiumVersion Version>
class InvertedPendulum final : public MujocoEnvironment {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 1048576> num_envs = 1;
    std::optional<std::int64_t> max_episode_steps;  // default 1000 (the registration); 0: no limit
    ObservationLayout observation = ObservationLayout::gymnasium;
    bool autoreset = true;
    config::Bounded<std::int64_t, 1, 256> threads = 1;  // sub-environments stepped in parallel
    config::Bounded<std::int64_t, 1, 1000> frame_skip = 2;
    config::Bounded<double, 0.0, 1.0> reset_noise_scale = 0.01;
    std::string model;  // another MJCF file with the same joints (empty: the shipped model)
  };
  InvertedPendulum(const Config& c, BuildContext&)
      : MujocoEnvironment(std::make_shared<const InvertedPendulumTask>(
                              InvertedPendulumRules{Version, static_cast<int>(c.frame_skip.value), c.reset_noise_scale}),
                          {c.num_envs, c.max_episode_steps, c.observation, c.autoreset, c.threads, c.model}) {}
};

}  // namespace

ATHLETES_REGISTER(Environment, InvertedPendulum<GymnasiumVersion::v4>, "InvertedPendulum-v4");
ATHLETES_REGISTER(Environment, InvertedPendulum<GymnasiumVersion::v5>, "InvertedPendulum-v5");

}  // namespace athletes::mujoco
