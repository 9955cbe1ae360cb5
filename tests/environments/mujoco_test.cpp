// The MuJoCo environments: golden rows from libmujoco 2.2.2 with Gymnasium's models, Gymnasium's
// batching, reset and version semantics, thread-count independence, exact resume, and the Physics'
// step and its mjd_transitionFD gradient against finite differences of the step itself.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>
#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "athletes/check_env.hpp"
#include "athletes/physics.hpp"
#include "athletes/transition_buffer.hpp"
#include "environments/mujoco/mujoco_physics.hpp"
#include "support/environments.hpp"
#include "support/helpers.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

struct MujocoCase {
  std::string id, tag;
};
const std::vector<MujocoCase> kMujocoEnvs = {{"InvertedPendulum-v4", "invertedpendulum"}, {"Hopper-v4", "hopper"}};

at::Tensor random_actions(const Environment& env, at::Generator& g, double overshoot = 1.2) {
  const auto& box = env.spec().action_space;
  const auto B = env.spec().num_envs, U = box.flat_size();
  at::Tensor low = at::tensor(box.low, at::kDouble), high = at::tensor(box.high, at::kDouble);
  // Beyond the box now and then: MuJoCo clamps ctrl, Hopper's cost sees the raw action.
  at::Tensor u = at::rand({B, U}, g, at::kDouble) * overshoot * 2 - overshoot;
  return ((u + 1) * 0.5 * (high - low) + low).to(at::kFloat);
}

struct Recording {
  std::vector<at::Tensor> observation, state, reward, done;
};

Recording roll(Environment& env, std::uint64_t action_seed, int steps) {
  auto g = at::make_generator<at::CPUGeneratorImpl>(action_seed);
  Recording r;
  for (int t = 0; t < steps; ++t) {
    StepResult s = env.step(random_actions(env, g));
    r.observation.push_back(s.observation.clone());
    r.state.push_back(s.state.clone());
    r.reward.push_back(s.reward.clone());
    r.done.push_back(at::logical_or(s.terminated, s.truncated).clone());
  }
  return r;
}

void require_identical(const Recording& a, const Recording& b) {
  REQUIRE(a.state.size() == b.state.size());
  for (std::size_t t = 0; t < a.state.size(); ++t) {
    CAPTURE(t);
    REQUIRE(at::equal(a.observation[t], b.observation[t]));
    REQUIRE(at::equal(a.state[t], b.state[t]));
    REQUIRE(at::equal(a.reward[t], b.reward[t]));
    REQUIRE(at::equal(a.done[t], b.done[t]));
  }
}

}  // namespace

TEST_CASE("MuJoCo golden one-step cases, trajectories and resets match libmujoco with Gymnasium's models",
          "[env][golden][mujoco]") {
  for (const auto& e : kMujocoEnvs) {
    for (const std::string kind : {"setstate", "traj", "resets"}) {
      CAPTURE(e.id, kind);
      // The tolerance: 1e-9 absolute per float64 value (the environment's stated default),
      // float32 observations within 1 ulp, every flag equal.
      auto report = check_environment(e.id, golden("mujoco/" + kind + "_" + e.tag + ".csv"), {0.0, std::nullopt, 1});
      INFO(report.table());
      CHECK(report.passed());
      CHECK(report.rows >= 20);
      double worst = 0;
      for (const auto& c : report.columns)
        if (!c.float32) worst = std::max(worst, c.max_abs_error);
      // Measured: InvertedPendulum bit for bit, Hopper ≤ 2e-14 (its model writes 0.2 where the
      // reference's conversion to local coordinates left 0.19999999999999996).
      CHECK(worst < 1e-12);
      if (e.tag == "invertedpendulum") CHECK(worst == 0.0);
    }
  }
}

TEST_CASE("check-env fails a MuJoCo row beyond 1e-9 and names its column", "[env][golden][mujoco][cli]") {
  std::ifstream in(golden("mujoco/setstate_hopper.csv"));
  std::stringstream all;
  all << in.rdbuf();
  std::string text = all.str();
  // Shift the first row's ns_qvel3 (column 27 of 0-based cells: case, kind, 6 qpos, 6 qvel, 3 actions, 6 ns_qpos) by 1e-8.
  const auto first = text.find('\n') + 1, end = text.find('\n', first);
  std::vector<std::string> cells;
  std::stringstream ss(text.substr(first, end - first));
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  const std::size_t col = 2 + 12 + 3 + 6 + 3;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", std::stod(cells[col]) + 1e-8);
  cells[col] = buf;
  std::string row;
  for (std::size_t i = 0; i < cells.size(); ++i) row += (i ? "," : "") + cells[i];
  auto dir = scratch_dir("check-env-mujoco");
  write_text(dir / "bad.csv", text.substr(0, first) + row + text.substr(end));
  auto bad = run_command(cli() + " check-env --env Hopper-v4 --cases " + (dir / "bad.csv").string());
  CHECK(bad.exit_code == 3);
  CHECK_THAT(bad.output, Catch::Matchers::Contains("ns_qvel3") && Catch::Matchers::Contains("FAIL"));
  auto loose = run_command(cli() + " check-env --env Hopper-v4 --abs-tolerance 1e-7 --cases " + (dir / "bad.csv").string());
  CHECK(loose.exit_code == 0);
}

TEST_CASE("MuJoCo spaces, coordinates and layouts are Gymnasium's", "[env][mujoco]") {
  auto pend = make_env("{type: InvertedPendulum-v4}");
  const auto& ps = pend->spec();
  CHECK(ps.max_episode_steps == 1000);
  CHECK(ps.dt == Approx(0.04).epsilon(1e-15));
  CHECK(ps.action_space.low == std::vector<double>{-3.0});
  CHECK(ps.action_space.high == std::vector<double>{3.0});
  CHECK(ps.observation_space.flat_size() == 4);
  CHECK(ps.coordinates.names == std::vector<std::string>{"slider", "hinge"});
  CHECK(ps.coordinates.is_angle == std::vector<bool>{false, true});
  CHECK(ps.coordinates.is_invariant == std::vector<bool>{false, false});  // the slider's rail has ends
  CHECK(ps.reward_threshold == 950.0);

  auto hop = make_env("{type: Hopper-v4}");
  const auto& hs = hop->spec();
  CHECK(hs.dt == Approx(0.008).epsilon(1e-15));
  CHECK(hs.observation_space.flat_size() == 11);
  CHECK(hs.action_space.flat_size() == 3);
  CHECK(hs.coordinates.names == std::vector<std::string>{"rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint"});
  CHECK(hs.state_names.size() == 12);
  CHECK(hs.coordinates.is_invariant == std::vector<bool>{true, false, false, false, false, false});
  StepResult r = hop->reset(3);
  // The state keeps rootx where the observation drops it.
  CHECK(r.state.size(1) == 12);
  CHECK(r.observation[0][0].item<float>() == static_cast<float>(r.state[0][1].item<double>()));

  auto wide = make_env("{type: Hopper-v4, exclude_current_positions_from_observation: false}");
  CHECK(wide->spec().observation_space.flat_size() == 12);
  auto generalized = make_env("{type: Hopper-v4, observation: generalized}");
  CHECK(generalized->spec().observation_space.flat_size() == 12);
  StepResult g = generalized->reset(3);
  CHECK(at::equal(g.observation, g.state.to(at::kFloat)));

  CHECK_THROWS_WITH(make_env("{type: Hopper-v4, healthy_z_range: {low: 1, high: 0.5}}"),
                    Catch::Matchers::Contains("healthy_z_range"));
  CHECK_THROWS_WITH(make_env("{type: Hopper-v4, model: /nonexistent/hopper.xml}"),
                    Catch::Matchers::Contains("/nonexistent/hopper.xml"));
}

TEST_CASE("v4 rewards the terminal step, v5 does not", "[env][mujoco]") {
  for (const std::string family : {"InvertedPendulum", "Hopper"}) {
    CAPTURE(family);
    for (const std::string version : {"v4", "v5"}) {
      auto env = make_env("{type: " + family + "-" + version + ", autoreset: false}");
      env->reset(0);
      at::Tensor x = physical(*env).state();
      if (family == "InvertedPendulum") x[0][1] = 0.5;  // beyond 0.2 rad: terminates at once
      else x[0][2] = 0.5;                              // torso pitch beyond 0.2
      physical(*env).set_state(x);
      const auto U = env->spec().action_space.flat_size();
      StepResult r = env->step(at::zeros({1, U}, at::kFloat));
      CHECK(r.terminated[0].item<bool>());
      const double reward = r.reward[0].item<double>();
      const double forward = family == "Hopper" ? (r.state[0][0].item<double>() - x[0][0].item<double>()) / 0.008 : 0.0;
      CHECK(reward - forward == Approx(version == "v4" ? 1.0 : 0.0).margin(1e-9));
    }
  }
}

TEST_CASE("sub-environments are independent of batching and of the thread count", "[env][mujoco][threads]") {
  for (const auto& e : kMujocoEnvs) {
    CAPTURE(e.id);
    auto one = make_env("{type: " + e.id + ", num_envs: 6, threads: 1}");
    auto two = make_env("{type: " + e.id + ", num_envs: 6, threads: 2}");
    auto three = make_env("{type: " + e.id + ", num_envs: 6, threads: 3}");
    one->reset(11), two->reset(11), three->reset(11);
    const int steps = e.tag == "hopper" ? 300 : 400;  // several auto-resets in both
    Recording a = roll(*one, 5, steps), b = roll(*two, 5, steps), c = roll(*three, 5, steps);
    require_identical(a, b);
    require_identical(a, c);
    std::int64_t finished = 0;
    for (const auto& d : a.done) finished += d.sum().item<std::int64_t>();
    CHECK(finished >= 6);
    // Sub-environment i of a batch seeded with s is a single environment seeded with s + i.
    auto single = make_env("{type: " + e.id + ", num_envs: 1}");
    StepResult r = single->reset(11 + 4);
    auto batch = make_env("{type: " + e.id + ", num_envs: 6}");
    StepResult rb = batch->reset(11);
    CHECK(at::equal(r.state[0], rb.state[4]));
  }
}

TEST_CASE("a MuJoCo environment resumes exactly from its saved state", "[env][mujoco][resume]") {
  for (const auto& e : kMujocoEnvs) {
    CAPTURE(e.id);
    auto env = make_env("{type: " + e.id + ", num_envs: 4}");
    env->reset(2);
    roll(*env, 1, 150);
    TensorMap saved;
    env->save(saved, "env.");
    Recording expected = roll(*env, 9, 150);
    auto resumed = make_env("{type: " + e.id + ", num_envs: 4}");
    resumed->reset(77);  // a different state: load must replace all of it
    resumed->load(saved, "env.");
    require_identical(expected, roll(*resumed, 9, 150));
  }
}

TEST_CASE("MuJoCo Physics steps as the environment does and its gradient matches finite differences",
          "[env][mujoco][physics][derivatives]") {
  // The shipped RK4 models (differences of the whole step) and the same models under MuJoCo's
  // Euler integrator (mjd_transitionFD chained over the sub-steps).
  auto dir = scratch_dir("mujoco-euler");
  std::vector<std::pair<std::string, Integrator>> cases;
  for (const auto& e : kMujocoEnvs) {
    cases.push_back({"{type: " + e.id + ", num_envs: 1, autoreset: false}", Integrator::rk4});
    const std::string asset = e.tag == "hopper" ? "hopper.xml" : "inverted_pendulum.xml";
    std::string xml(mujoco::embedded_asset(asset));
    const auto at = xml.find("integrator=\"RK4\"");
    REQUIRE(at != std::string::npos);
    xml.replace(at, 16, "integrator=\"Euler\"");
    write_text(dir / asset, xml);
    cases.push_back({"{type: " + e.id + ", num_envs: 1, autoreset: false, model: " + (dir / asset).string() + "}",
                     Integrator::semi_implicit_euler});
  }
  for (const auto& [yaml, integrator] : cases) {
    CAPTURE(yaml);
    auto env = make_env(yaml);
    auto physics = physics_of(*env);
    REQUIRE(physics);
    CHECK(physics->integrator() == integrator);
    auto g = at::make_generator<at::CPUGeneratorImpl>(4);
    // States after some random steps (the hopper in the air and on the ground).
    env->reset(1);
    std::vector<at::Tensor> xs, us;
    for (int t = 0; t < 60; ++t) {
      at::Tensor a = random_actions(*env, g, 0.9);
      if (t % 6 == 5) {
        at::Tensor x = physical(*env).state();
        // The Physics' step is a one-step golden case: reset, set_state, step.
        env->reset(0);
        physical(*env).set_state(x);
        StepResult r = env->step(a);
        at::Tensor want = r.state;
        at::Tensor got = physics->step(x, a.to(at::kDouble));
        // Equal up to the solver's warm start (the environment's reset ran a forward pass first).
        CHECK(at::allclose(got, want, 0, 1e-12));
        CHECK(at::allclose(physics->reward(x, a.to(at::kDouble), got), r.reward, 1e-6, 1e-9));
        CHECK(at::equal(physics->terminated(got), r.terminated));
        CHECK(at::allclose(physics->observe(got).to(at::kFloat), r.observation, 1e-7, 1e-7));
        xs.push_back(x);
        us.push_back(a.to(at::kDouble));
        if (r.terminated[0].item<bool>()) env->reset(static_cast<std::uint64_t>(t));
      } else {
        if (env->step(a).terminated[0].item<bool>()) env->reset(static_cast<std::uint64_t>(t));
      }
    }
    const at::Tensor X = at::cat(xs), U = at::cat(us);
    const auto B = X.size(0), S = X.size(1), A = U.size(1);
    // Autograd through the physics: the Jacobian row by row.
    at::Tensor x = X.clone().requires_grad_(true), u = U.clone().requires_grad_(true);
    at::Tensor next = physics->step(x, u);
    at::Tensor jx = at::empty({B, S, S}, at::kDouble), ju = at::empty({B, S, A}, at::kDouble);
    for (std::int64_t k = 0; k < S; ++k) {
      auto grads = torch::autograd::grad({next.select(1, k).sum()}, {x, u}, {}, true);
      jx.select(1, k).copy_(grads[0]);
      ju.select(1, k).copy_(grads[1]);
    }
    // Central differences of the whole step (frame_skip sub-steps) in float64, with another ε than
    // the Physics' own 1e-6.
    const double eps = 1e-5;
    at::Tensor fx = at::empty_like(jx), fu = at::empty_like(ju);
    for (std::int64_t j = 0; j < S; ++j) {
      at::Tensor d = at::zeros_like(X);
      d.select(1, j).fill_(eps);
      fx.select(2, j).copy_((physics->step(X + d, U) - physics->step(X - d, U)) / (2 * eps));
    }
    for (std::int64_t j = 0; j < A; ++j) {
      at::Tensor d = at::zeros_like(U);
      d.select(1, j).fill_(eps);
      fu.select(2, j).copy_((physics->step(X, U + d) - physics->step(X, U - d)) / (2 * eps));
    }
    const double scale_x = fx.abs().max().item<double>(), scale_u = fu.abs().max().item<double>();
    const double err_x = (jx - fx).abs().max().item<double>() / scale_x;
    const double err_u = (ju - fu).abs().max().item<double>() / scale_u;
    INFO("max |∂x'/∂x error| / max |∂x'/∂x| = " << err_x << ", for ∂x'/∂u " << err_u << " (B = " << B << ")");
    // Contacts make the step only piecewise smooth: on Hopper's ground states differences with
    // ε 1e-5 and 1e-6 differ by up to 3.3e-4 of the largest entry (measured); elsewhere < 1e-6.
    const double tolerance = yaml.find("Hopper") != std::string::npos ? 1e-3 : 1e-4;
    CHECK(err_x < tolerance);
    CHECK(err_u < tolerance);
    // The gradient is not the identity or zero: the dynamics act within a step.
    CHECK((jx - at::eye(S, at::kDouble)).abs().max().item<double>() > 1e-3);
    CHECK(ju.abs().max().item<double>() > 1e-3);
  }
}

TEST_CASE("the MuJoCo actuator map is gear times the clamped control on the driven joint", "[env][mujoco][physics]") {
  auto env = make_env("{type: Hopper-v4}");
  auto physics = std::dynamic_pointer_cast<const mujoco::MujocoPhysics>(physics_of(*env));
  REQUIRE(physics);
  at::Tensor u = at::tensor({0.5, -2.0, 0.25}, at::kDouble).unsqueeze(0);
  at::Tensor f = physics->generalized_force(u);
  CHECK(at::allclose(f, at::tensor({0.0, 0.0, 0.0, 100.0, -200.0, 50.0}, at::kDouble).unsqueeze(0)));
}

TEST_CASE("Hopper is invariant to shifting rootx, as its coordinates declare", "[environments][mujoco]") {
  // MuJoCo's own step from states moved 3 m along the floor (contacts included: the hopper starts
  // standing on its foot, and under random actions it falls): the next states move by the same
  // 3 m, the rewards and terminations are the same.
  auto env = make_env("{type: Hopper-v4, num_envs: 8}");
  const Transitions t = random_transitions(*env, 64, 9);
  const auto physics = physics_of(*env);
  const at::Tensor shift = at::zeros({1, 12}, t.x.options()).index_fill_(1, at::tensor({0L}), 3.0);
  const at::Tensor u = t.u.to(t.x.scalar_type());
  const at::Tensor next = physics->step(t.x, u), moved = physics->step(t.x + shift, u);
  CHECK((moved - shift - next).abs().max().item<double>() < 1e-9);
  CHECK((physics->reward(t.x + shift, u, moved) - physics->reward(t.x, u, next)).abs().max().item<double>() < 1e-9);
  CHECK(physics->terminated(moved).equal(physics->terminated(next)));
  // falls among them: the declaration is tested where the floor acts hardest
  CHECK((t.continues < 0.5).any().item<bool>());
}
