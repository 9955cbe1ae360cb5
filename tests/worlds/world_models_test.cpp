// The registered world models: they build for every physical environment, predict finite
// states of the right shape, fit, save and load exactly; LNNc learns the pendulum (CI-sized).
#include <catch2/catch.hpp>
#include <dlfcn.h>
#include <torch/torch.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <optional>

#include "athletes/build_context.hpp"
#include "athletes/config/yaml.hpp"
#include "athletes/log.hpp"
#include "athletes/physics.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"
#include "support/environments.hpp"
#include "support/world_models.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/common/random_transitions.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

// A smooth state feedback u = tanh(0.3 Σ x) for full-mode models, which need an acting policy.
struct FeedbackActor final : Actor {
  at::Tensor physical_input(const at::Tensor& x) const override { return at::tanh(0.3 * x.sum(1, true)); }
};

// One-step θ̇ RMSE of the constant-velocity predictor on `data`.
double constant_velocity_rmse(const Transitions& d, std::int64_t dim) { return (d.x_next.select(1, dim) - d.x.select(1, dim)).pow(2).mean().sqrt().item<double>(); }

}  // namespace

TEST_CASE("every world model builds, predicts, fits, saves and loads on every physical environment", "[worlds]") {
  const std::vector<std::string> models = {
      "{type: MLP, training: {num_sgd_iters: 5}}",
      "{type: MLP, predicts: derivative, rk4: true, training: {num_sgd_iters: 5}}",
      "{type: BlockNet, training: {num_sgd_iters: 5}}",
      "{type: EnsembleBlockNet, members: 3, training: {num_sgd_iters: 5}}",
      "{type: LNNc, training: {num_sgd_iters: 5}}",
      "{type: LNNc, architecture: mlp, ensemble: 2, generalized: true, training: {num_sgd_iters: 5}}",
      "{type: LNNc, mode: full, derivatives: autograd, integrator: rk4, training: {num_sgd_iters: 5}}",
      "{type: LNNc, polynomial_degree: 2, training: {num_sgd_iters: 5, head_features: base}}",
      "{type: SINDy, ensemble: 3, training: {num_sgd_iters: 5}}",
      "{type: GroundTruth}"};
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"}) {
    auto env = make_env("{type: " + id + ", num_envs: 8}");
    const Transitions data = random_transitions(*env, 8, 3);
    TransitionBuffer buffer;
    buffer.append(data);
    for (const auto& yaml : models) {
      INFO(id << " " << yaml);
      auto model = make_model(yaml, *env);
      const FeedbackActor feedback;
      const Actor* actor = yaml.find("mode: full") != std::string::npos ? &feedback : nullptr;
      Metrics m = model->update(buffer, actor);
      auto next = model->dynamics(data.x, data.u, actor);
      CHECK(next.sizes() == data.x.sizes());
      CHECK(next.isfinite().all().item<bool>());
      CHECK(model->reward(data.x, data.u, next).size(0) == data.size());
      CHECK(model->continues(next).size(0) == data.size());
      for (const auto& [k, v] : m) CHECK(std::isfinite(v));
      TensorMap saved;
      model->save(saved, "w.");
      auto copy = make_model(yaml, *env, 99);  // other initial parameters
      copy->load(saved, "w.");
      CHECK(copy->dynamics(data.x, data.u, actor).equal(next));
      CHECK(copy->reward(data.x, data.u, next).equal(model->reward(data.x, data.u, next)));
      CHECK(copy->continues(next).equal(model->continues(next)));
    }
  }
}

TEST_CASE("LNNc's closed-form and autograd derivative paths give the same model", "[worlds][lnnc]") {
  auto env = make_env("{type: CartPole-v1, num_envs: 8}");
  const Transitions data = random_transitions(*env, 4, 5);
  auto closed = make_model("{type: LNNc, training: {precision: float64}}", *env);
  auto autograd = make_model("{type: LNNc, derivatives: autograd, training: {precision: float64}}", *env);
  auto a = closed->dynamics(data.x, data.u, nullptr), b = autograd->dynamics(data.x, data.u, nullptr);
  CHECK(((a - b).abs().max() / b.abs().max()).item<double>() <= 1e-10);
  // The plain-MLP Lagrangian's contracted closed form, with an ensemble and the |q̇|² term.
  const std::string mlp = "architecture: mlp, ensemble: 2, velocity_regularizer: 0.1, training: {precision: float64}}";
  auto mlp_closed = make_model("{type: LNNc, " + mlp, *env), mlp_autograd = make_model("{type: LNNc, derivatives: autograd, " + mlp, *env);
  auto c = mlp_closed->dynamics(data.x, data.u, nullptr), d = mlp_autograd->dynamics(data.x, data.u, nullptr);
  CHECK(((c - d).abs().max() / d.abs().max()).item<double>() <= 1e-10);
}

TEST_CASE("LNNc learns the pendulum: one-step θ̇ RMSE ≤ 10% of constant velocity's (CI-sized)", "[worlds][lnnc][learning]") {
  auto env = make_env("{type: Pendulum-v1, num_envs: 32}");
  TransitionBuffer train;
  train.append(random_transitions(*env, 625, 1));  // 20,000 random-action transitions
  const Transitions held_out = random_transitions(*env, 63, 2);
  auto model = make_model(
      "{type: LNNc, architecture: mlp, num_lagrangians: 1000, training: {num_sgd_iters: 1500, lr: 1.0e-3, weight_decay: 0.0,"
      " learn_reward: false, learn_continue: false}}",
      *env);
  Metrics m = model->update(train, nullptr);
  const double rmse = std::sqrt(dynamic_cast<LearnedWorld&>(*model).one_step_error(held_out)[1].item<double>());
  const double baseline = constant_velocity_rmse(held_out, 1);
  INFO("θ̇ RMSE " << rmse << " vs constant velocity " << baseline << ", non-finite rows " << m["non_finite_rows"]);
  CHECK(rmse <= 0.1 * baseline);
  CHECK(m["non_finite_rows"] == 0);
}

TEST_CASE("LNNc starts from the sign of L under which the mass matrix is positive definite", "[worlds][lnnc]") {
  // A random Lagrangian's M = ∂²L/∂q̇² is negative on most states for about half the seeds;
  // L and −L give the same motion, and the model flips to the positive one on its first data.
  auto env = make_env("{type: Pendulum-v1, num_envs: 32}");
  TransitionBuffer data;
  data.append(random_transitions(*env, 8, 1));
  for (const char* arch : {"mlp", "blocks"}) {
    for (std::uint64_t seed = 0; seed < 8; ++seed) {
      auto model = make_model(std::string("{type: LNNc, architecture: ") + arch +
                                  ", hidden: [32, 32], num_lagrangians: 4, training: {num_sgd_iters: 1, lr: 1.0e-9}}",
                              *env, seed);
      const Metrics m = model->update(data, nullptr);
      INFO(arch << " seed " << seed);
      CHECK(m.at("mass_not_pd_fraction") < 0.5);
    }
  }
}

TEST_CASE("LNNc's physical margin reads its mass matrix plus εI, the same through both derivative paths", "[worlds][lnnc]") {
  // One coordinate: M + εI is a number and the margin its sign. A random L's M is negative on
  // most states for some seeds; the first fit orients L so that it is positive on most (the test
  // above); an ε far above |M| makes it positive everywhere.
  auto env = make_env("{type: Pendulum-v1, num_envs: 32}");
  TransitionBuffer data;
  data.append(random_transitions(*env, 8, 1));
  const Transitions all = data.all();
  const std::string lnnc = "{type: LNNc, architecture: mlp, hidden: [32, 32], num_lagrangians: 4, training: {num_sgd_iters: 1, lr: 1.0e-9}";
  int negative_at_first = 0;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    INFO("seed " << seed);
    auto model = make_model(lnnc + "}", *env, seed);
    const at::Tensor before = model->physical_margin(all.x, all.u);
    REQUIRE(before.defined());
    REQUIRE(before.size(0) == all.size());
    CHECK(before.abs().sub(1.0).abs().max().item<double>() < 1e-12);  // ±1: a 1 × 1 matrix
    negative_at_first += (before <= 0).to(at::kDouble).mean().item<double>() > 0.5;
    model->update(data, nullptr);
    CHECK((model->physical_margin(all.x, all.u) > 0).to(at::kDouble).mean().item<double>() >= 0.5);
    auto stiff = make_model(lnnc + ", mass_regularizer: 1.0e6}", *env, seed);
    CHECK((stiff->physical_margin(all.x, all.u) > 0).all().item<bool>());
  }
  CHECK(negative_at_first > 0);

  // Two coordinates: an eigenvalue ratio in [-1, 1], the same through autograd's Hessian, → 1
  // as εI dominates.
  auto acrobot = make_env("{type: Acrobot-v1, num_envs: 16}");
  const Transitions a = random_transitions(*acrobot, 4, 2);
  const std::string two = "{type: LNNc, architecture: mlp, hidden: [16, 16], num_lagrangians: 2, ";
  const at::Tensor closed = make_model(two + "derivatives: closed_form}", *acrobot, 3)->physical_margin(a.x, a.u);
  const at::Tensor reference = make_model(two + "derivatives: autograd}", *acrobot, 3)->physical_margin(a.x, a.u);
  CHECK(closed.abs().max().item<double>() <= 1.0 + 1e-12);
  CHECK((closed - reference).abs().max().item<double>() < 1e-5);
  CHECK(closed.std().item<double>() > 0.0);  // a state-dependent M
  const at::Tensor stiff = make_model(two + "mass_regularizer: 1.0e6}", *acrobot, 3)->physical_margin(a.x, a.u);
  CHECK(stiff.min().item<double>() > 0.99);
  at::Tensor blown = a.x.narrow(0, 0, 2).clone();
  blown[0][2] = INFINITY;  // a state the model blew up to: no kinetic energy, and no solver error
  const at::Tensor margins = make_model(two + "derivatives: closed_form}", *acrobot, 3)->physical_margin(blown, a.u.narrow(0, 0, 2));
  CHECK(margins[0].item<double>() == -INFINITY);
  CHECK(std::isfinite(margins[1].item<double>()));
  // A model with no physics of its own to break says nothing, nor does an ensemble of them; an
  // ensemble of LNNc says where its members' smallest is.
  CHECK_FALSE(make_model("{type: MLP, hidden: [8]}", *acrobot)->physical_margin(a.x, a.u).defined());
  CHECK_FALSE(make_model("{type: Ensemble, members: 2, member: {type: MLP, hidden: [8]}}", *acrobot)->physical_margin(a.x, a.u).defined());
  const at::Tensor members = make_model("{type: Ensemble, members: 3, member: " + two + "derivatives: closed_form}}", *acrobot, 3)
                                 ->physical_margin(a.x, a.u);
  REQUIRE(members.defined());
  CHECK(members.size(0) == a.x.size(0));
  CHECK(members.abs().max().item<double>() <= 1.0 + 1e-12);
  const at::Tensor stiff_members =
      make_model("{type: Ensemble, members: 3, member: " + two + "mass_regularizer: 1.0e6}}", *acrobot, 3)->physical_margin(a.x, a.u);
  CHECK(stiff_members.min().item<double>() > 0.99);
}

TEST_CASE("transition buffers refuse non-finite rows and keep the newest up to their capacity", "[worlds][buffer]") {
  TransitionBuffer buffer(5);
  auto x = at::arange(8, at::kDouble).reshape({4, 2});
  Transitions t{x, at::ones({4, 1}, at::kDouble), x + 1, at::zeros({4}, at::kDouble), at::ones({4}, at::kDouble)};
  t.x_next[1][0] = NAN;
  buffer.append(t);
  CHECK(buffer.size() == 3);
  CHECK(buffer.rejected() == 1);
  buffer.append({x + 10, at::ones({4, 1}, at::kDouble), x + 11, at::zeros({4}, at::kDouble), at::ones({4}, at::kDouble)});
  CHECK(buffer.size() == 5);
  CHECK(buffer.all().x[0][0].item<double>() == 6.0);  // the oldest rows went first
}

TEST_CASE("features bounded whatever the state are not standardised by the data's spread", "[worlds][encoding]") {
  // CartPole: q = (x, θ), θ an angle. Base features: sin θ, cos θ, wrapped θ, x, ẋ, θ̇.
  Coordinates c;
  c.names = {"x", "theta"};
  c.is_angle = {false, true};
  const StateEncoding e(c, /*raw_angles=*/true, /*degree=*/2);
  const std::vector<bool> b = e.bounded_features();
  REQUIRE(b.size() == static_cast<std::size_t>(e.size()));
  CHECK(std::vector<bool>(b.begin(), b.begin() + 6) == std::vector<bool>{true, true, true, false, false, false});
  CHECK(b[6] == true);    // sin θ · sin θ
  CHECK(b[7] == true);    // sin θ · cos θ
  CHECK(b[9] == false);   // sin θ · x
  // States near upright, as a trained agent's: cos θ varies by ~0.005 there.
  const at::Tensor x = at::cat({at::randn({512, 1}, at::kDouble), 0.1 * at::randn({512, 1}, at::kDouble),
                                at::randn({512, 2}, at::kDouble)}, 1);
  Standardizer s;
  s.fit(e.features(x), b);
  const at::Tensor fallen = at::tensor({0.0, 3.1, 0.0, 0.0}, at::kDouble).reshape({1, 4});
  const at::Tensor f = s(e.features(fallen));
  CHECK(f[0][1].item<double>() == Approx(std::cos(3.1)));  // cos θ as it is, not 400 deviations out
  CHECK(f.abs().max().item<double>() < 100);
  Standardizer by_spread;
  by_spread.fit(e.features(x));
  CHECK(by_spread(e.features(fallen)).abs().max().item<double>() > 100);  // what diverged
}

TEST_CASE("LNNc integrates CartPole (an explicit-Euler simulator) with semi-implicit Euler by default", "[worlds][lnnc][integrator]") {
  auto env = make_env("{type: CartPole-v1, num_envs: 8}");
  const Transitions data = random_transitions(*env, 2, 4);
  auto by_default = make_model("{type: LNNc, architecture: mlp, training: {precision: float64}}", *env);
  auto semi = make_model("{type: LNNc, architecture: mlp, integrator: semi_implicit_euler, training: {precision: float64}}", *env);
  auto euler = make_model("{type: LNNc, architecture: mlp, integrator: euler, training: {precision: float64}}", *env);
  const at::Tensor a = by_default->dynamics(data.x, data.u, nullptr);
  CHECK(a.equal(semi->dynamics(data.x, data.u, nullptr)));
  CHECK_FALSE(a.equal(euler->dynamics(data.x, data.u, nullptr)));
  // Acrobot's RK4 stays RK4.
  auto acrobot = make_env("{type: Acrobot-v1, num_envs: 8}");
  const Transitions d2 = random_transitions(*acrobot, 2, 4);
  auto rk4_default = make_model("{type: LNNc, architecture: mlp, training: {precision: float64}}", *acrobot);
  auto rk4 = make_model("{type: LNNc, architecture: mlp, integrator: rk4, training: {precision: float64}}", *acrobot);
  CHECK(rk4_default->dynamics(d2.x, d2.u, nullptr).equal(rk4->dynamics(d2.x, d2.u, nullptr)));
}

TEST_CASE("a long fit's resident size stays bounded (free pages are released within the fit)", "[worlds][lnnc][memory]") {
  if (!dlsym(RTLD_DEFAULT, "mallctl")) {
    SUCCEED("not running under jemalloc");
    return;
  }
  auto resident_mb = [] {
    std::ifstream statm("/proc/self/statm");
    long size = 0, pages = 0;
    statm >> size >> pages;
    return static_cast<double>(pages * sysconf(_SC_PAGESIZE)) / 1e6;
  };
  // An RK4 LNNc: its stage states' graphs left ~2.4 MB a step of kept pages that later steps
  // could not reuse, so a fit's resident size grew with its length (world_accuracy's 3000 steps
  // of Acrobot's full-mode fit reached 23.8 GB). The second fit of as many steps must not add
  // what the first already needed.
  auto env = make_env("{type: Pendulum-v1, num_envs: 8}");
  auto model = make_model("{type: LNNc, mode: partial, architecture: mlp, hidden: [64, 64], integrator: rk4, training: {num_sgd_iters: 250}}", *env);
  TransitionBuffer data;
  data.append(random_transitions(*env, 64, 1));
  model->update(data, nullptr);
  const double after_first = resident_mb();
  model->update(data, nullptr);
  const double after_second = resident_mb();
  INFO("resident MB after the first fit " << after_first << ", after the second " << after_second);
  CHECK(after_second - after_first < 200);
}

TEST_CASE("the reward and continue heads train on the host kernels as through autograd", "[worlds][host]") {
  // The same batches (one seed), the heads' SGD steps on HostMlp or through autograd (float32):
  // after an update both predict the same rewards and continue probabilities.
  for (const std::string id : {"Pendulum-v1", "CartPole-v1"}) for (const std::string loss : {"", "continue_loss: cross_entropy, balance_continues: true, "}) {
    INFO(id << " " << loss);
    auto env = make_env("{type: " + id + ", num_envs: 16}");
    TransitionBuffer data;
    Transitions recorded = random_transitions(*env, 8, 21);
    if (id == "CartPole-v1") {  // some terminations for the weights to act on: the pole beyond 0.1 rad
      recorded.continues = (recorded.x_next.select(1, 1).abs() < 0.1).to(recorded.continues.scalar_type());
      REQUIRE((recorded.continues < 0.5).any().item<bool>());
    }
    data.append(recorded);
    const std::string common = "{type: MLP, hidden: [32, 32], training: {" + loss + "num_sgd_iters: 25, batch_size: 64, lr_reward: 1.0e-2, host_kernels: ";
    auto host = make_model(common + "true}}", *env, 4), reference = make_model(common + "false}}", *env, 4);
    const Metrics mh = host->update(data, nullptr), mr = reference->update(data, nullptr);
    const Transitions all = data.all();
    torch::NoGradGuard no_grad;
    const at::Tensor r_host = host->reward(all.x, all.u, all.x_next), r_ref = reference->reward(all.x, all.u, all.x_next);
    const at::Tensor c_host = host->continues(all.x_next), c_ref = reference->continues(all.x_next);
    const double reward_error = ((r_host - r_ref).abs().max() / r_ref.abs().max()).item<double>();
    const double continue_error = (c_host - c_ref).abs().max().item<double>();
    INFO("reward " << reward_error << " continue " << continue_error);
    CHECK(reward_error <= 1e-4);
    CHECK(continue_error <= 1e-4);
    CHECK(mh.at("reward_loss") == Approx(mr.at("reward_loss")).epsilon(1e-4));
    CHECK(mh.at("continue_loss") == Approx(mr.at("continue_loss")).epsilon(1e-4));
    // and they learned: the heads moved from their initial predictions
    auto fresh = make_model(common + "true}}", *env, 4);
    CHECK((fresh->reward(all.x, all.u, all.x_next) - r_host).abs().max().item<double>() > 1e-2);
  }
}

TEST_CASE("a continue head with the cross-entropy and balanced classes learns rare terminations", "[worlds][continue]") {
  // CartPole transitions labelled as ending where the pole passes the 97th percentile of its
  // angle: 3 % terminations. The balanced cross-entropy head finds most of them and still says
  // "continue" on most of the rest; the thesis's unweighted squared error finds fewer.
  auto env = make_env("{type: CartPole-v1, num_envs: 16}");
  Transitions recorded = random_transitions(*env, 64, 5);
  const at::Tensor angle = recorded.x_next.select(1, 1);
  const double edge = angle.quantile(0.97).item<double>();
  recorded.continues = (angle < edge).to(recorded.continues.scalar_type());
  TransitionBuffer data;
  data.append(recorded);
  const at::Tensor ended = recorded.continues < 0.5;
  auto recall = [&](const std::string& loss) {
    auto model = make_model("{type: MLP, hidden: [32, 32], training: {" + loss + "num_sgd_iters: 400, batch_size: 128, lr_reward: 1.0e-3}}", *env, 2);
    model->update(data, nullptr);
    torch::NoGradGuard no_grad;
    const at::Tensor says_ended = model->continues(recorded.x_next).to(at::kDouble) < 0.5;
    const double found = says_ended.logical_and(ended).sum().item<double>() / ended.sum().item<double>();
    const double kept = says_ended.logical_not().logical_and(ended.logical_not()).sum().item<double>() /
                        ended.logical_not().sum().item<double>();
    return std::make_pair(found, kept);
  };
  const auto plain = recall(""), balanced = recall("continue_loss: cross_entropy, balance_continues: true, ");
  INFO("terminations found: squared error " << plain.first << ", balanced cross-entropy " << balanced.first
                                            << "; continuations kept " << plain.second << ", " << balanced.second);
  CHECK(balanced.first >= 0.8);
  CHECK(balanced.second >= 0.8);
  CHECK(balanced.first > plain.first + 0.2);
}

TEST_CASE("the heads' predictions without a graph run on HostMlp and equal the modules'", "[worlds][host]") {
  // Planning and dreaming's masks predict rewards and continuations without a graph: on HostMlp
  // (host_kernels), from the heads' flat parameters and the features computed on the host; with
  // a graph, through the modules and the ATen features. One model, both ways, after a fit (the
  // parameters and the standardisation moved) and on states it did not see; the MLP world's
  // base features and LNNc's wrapped angles with degree-2 products.
  const std::vector<std::string> models{
      "{type: MLP, hidden: [32, 32], training: {num_sgd_iters: 10, batch_size: 64, lr_reward: 1.0e-2}}",
      "{type: LNNc, mode: partial, hidden: [16, 16], polynomial_degree: 2, raw_angles: true, training: {num_sgd_iters: 5, batch_size: 64, lr_reward: 1.0e-2}}",
      "{type: LNNc, mode: partial, hidden: [16, 16], polynomial_degree: 2, raw_angles: true, training: {num_sgd_iters: 5, batch_size: 64, lr_reward: 1.0e-2, head_features: base}}"};
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1"})
  for (const std::string& yaml : models) {
    INFO(id << " " << yaml);
    auto env = make_env("{type: " + id + ", num_envs: 16}");
    TransitionBuffer data, unseen;
    data.append(random_transitions(*env, 8, 23));
    unseen.append(random_transitions(*env, 4, 24));
    auto model = make_model(yaml, *env, 5);
    model->update(data, nullptr);
    for (const Transitions& t : {data.all(), unseen.all()}) {
      at::Tensor r_host, c_host;
      {
        torch::NoGradGuard no_grad;
        r_host = model->reward(t.x, t.u, t.x_next);
        c_host = model->continues(t.x_next);
      }
      const at::Tensor r_module = model->reward(t.x, t.u, t.x_next).detach(), c_module = model->continues(t.x_next).detach();
      REQUIRE(r_host.sizes() == r_module.sizes());
      REQUIRE(c_host.sizes() == c_module.sizes());
      const double reward_error = ((r_host - r_module).abs().max() / r_module.abs().max()).item<double>();
      const double continue_error = (c_host - c_module).abs().max().item<double>();
      INFO("reward " << reward_error << " continue " << continue_error);
      CHECK(reward_error <= 1e-5);
      CHECK(continue_error <= 1e-5);
      CHECK(r_module.abs().max().item<double>() > 1e-3);
    }
  }
}

TEST_CASE("head_features: base gives a model's reward and continue heads an MLP model's inputs", "[worlds][encoding]") {
  // LNNc's dynamics see degree-2 products and raw angles; with head_features: base its heads see
  // what the MLP world's heads see (sin q, cos q, the other coordinates, the velocities): the
  // same parameter shapes and, fitted to the same data, the same standardisation of those inputs.
  auto env = make_env("{type: Acrobot-v1, num_envs: 8}");
  TransitionBuffer data;
  data.append(random_transitions(*env, 8, 31));
  auto saved_after_fit = [&](const std::string& yaml) {
    auto model = make_model(yaml, *env, 7);
    model->update(data, nullptr);
    TensorMap saved;
    model->save(saved, "w.");
    return saved;
  };
  auto head_shapes = [](const TensorMap& saved) {
    std::map<std::string, std::vector<std::int64_t>> shapes;
    for (const auto& [k, v] : saved)
      if (k.rfind("w.heads.", 0) == 0) shapes[k] = v.sizes().vec();
    return shapes;
  };
  const std::string lnnc = "{type: LNNc, mode: partial, hidden: [16, 16], polynomial_degree: 2, raw_angles: true, training: {num_sgd_iters: 5";
  const TensorMap mlp = saved_after_fit("{type: MLP, hidden: [16, 16], training: {num_sgd_iters: 5}}");
  const TensorMap base = saved_after_fit(lnnc + ", head_features: base}}"), model = saved_after_fit(lnnc + "}}");
  REQUIRE(!head_shapes(mlp).empty());
  CHECK(head_shapes(base) == head_shapes(mlp));
  CHECK(head_shapes(model) != head_shapes(mlp));
  REQUIRE(base.count("w.norm.head_feature_mean"));
  CHECK(base.at("w.norm.head_feature_mean").allclose(mlp.at("w.norm.feature_mean")));
  CHECK(base.at("w.norm.head_feature_inv_std").allclose(mlp.at("w.norm.feature_inv_std")));
  CHECK(!model.count("w.norm.head_feature_mean"));  // the dynamics' standardisation serves the heads
}

TEST_CASE("drop_invariant_coordinates makes a model's predictions invariant to shifting Hopper's rootx", "[worlds][encoding]") {
  // Hopper's rootx is declared invariant (a slide over a flat floor). With the option every
  // feature leaves it out: predictions from states moved along the floor move with them, the
  // reward and continue heads do not change, and the reward head still sees rootx's change (the
  // forward reward). Without it the predictions depend on where the hopper is.
  auto env = make_env("{type: Hopper-v4, num_envs: 8}");
  TransitionBuffer data;
  data.append(random_transitions(*env, 16, 13));
  const Transitions t = data.all();
  const at::Tensor shift = at::zeros({1, 12}, t.x.options()).index_fill_(1, at::tensor({0L}), 5.0);
  // A feedback of what the policy sees (Hopper's observation drops rootx): full mode's L holds the
  // actor, which must not look at rootx either.
  struct ObservationFeedback final : Actor {
    at::Tensor physical_input(const at::Tensor& x) const override {
      const at::Tensor s = at::tanh(0.3 * x.narrow(1, 1, x.size(1) - 1).sum(1, true));
      return at::cat({s, -0.5 * s, 0.25 * s}, 1);
    }
  } actor;
  for (const std::string model : {"{type: LNNc, mode: full, generalized: true, hidden: [16, 16], polynomial_degree: 2, integrator: semi_implicit_euler",
                                  "{type: MLP, hidden: [16, 16]"}) {
    const std::string training = ", training: {num_sgd_iters: 5, batch_size: 64, lr_reward: 1.0e-2";
    auto dropped = make_model(model + training + ", drop_invariant_coordinates: true}}", *env, 3);
    auto kept = make_model(model + training + "}}", *env, 3);
    const bool full = model.find("mode: full") != std::string::npos;
    dropped->update(data, full ? &actor : nullptr);
    kept->update(data, full ? &actor : nullptr);
    INFO(model);
    for (const bool graph : {false, true}) {  // the host heads and kernels, then the modules
      INFO("graph " << graph);
      std::optional<torch::NoGradGuard> no_grad;
      if (!graph) no_grad.emplace();
      auto moved_by = [&](WorldModel& m) {
        const at::Tensor next = m.dynamics(t.x, t.u, full ? &actor : nullptr);
        const at::Tensor moved = m.dynamics(t.x + shift, t.u, full ? &actor : nullptr);
        return (moved - shift - next).abs().max().item<double>();
      };
      CHECK(moved_by(*dropped) < 1e-4);
      CHECK(moved_by(*kept) > 1e-3);
      const at::Tensor r = dropped->reward(t.x, t.u, t.x_next), c = dropped->continues(t.x_next);
      CHECK((dropped->reward(t.x + shift, t.u, t.x_next + shift) - r).abs().max().item<double>() < 1e-4);
      CHECK((dropped->continues(t.x_next + shift) - c).abs().max().item<double>() < 1e-5);
      // rootx's change is an input of the reward head: twice the step forward, another reward
      const at::Tensor further = t.x_next + (t.x_next - t.x) * at::one_hot(at::tensor({0L}), 12).to(t.x.options());
      CHECK((dropped->reward(t.x, t.u, further) - r).abs().max().item<double>() > 1e-4);
    }
  }
}
