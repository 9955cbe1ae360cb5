// Planning's jets on host memory (host_jet.hpp): the classic systems' observations written in
// HostJet's ops against the same template on ATen jets and against float64, the policy's
// observation and clipped mean taken on host memory where no graph is recorded — the same numbers
// as the ATen ops that serve whenever a graph is needed (dreaming) — and the fallbacks.
#include <catch2/catch.hpp>
#include <cstring>
#include <torch/torch.h>

#include "algorithms/ppo/actor_critic.hpp"
#include "algorithms/ppo/ppo.hpp"
#include "athletes/numerics/host_jet.hpp"
#include "athletes/physics.hpp"
#include "support/environments.hpp"
#include "support/jets.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

double relative(const at::Tensor& a, const at::Tensor& b) {
  return ((a.to(at::kDouble) - b.to(at::kDouble)).abs().max() / b.abs().max().to(at::kDouble).clamp_min(1e-300)).item<double>();
}

bool same_bits(const at::Tensor& a, const at::Tensor& b) {
  if (a.defined() != b.defined()) return false;
  if (!a.defined()) return true;
  const at::Tensor x = a.contiguous(), y = b.contiguous();
  return x.sizes() == y.sizes() && std::memcmp(x.data_ptr(), y.data_ptr(), x.nbytes()) == 0;
}

}  // namespace

TEST_CASE("the classic observations' host jets equal their jet ops'", "[host][jets][planning]") {
  at::manual_seed(5);
  for (const std::string id : {"Pendulum-v1", "CartPole-v1", "Acrobot-v1", "MountainCarContinuous-v0"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 4}");
    const auto physics = physics_of(*env);
    const std::int64_t D = 2 * static_cast<std::int64_t>(env->spec().coordinates.size());
    const Jet x64 = curved_jet(at::randn({24, D}, at::kDouble) * 3);  // angles beyond ±π
    const Jet x = x64.to(at::kFloat);
    HostJet host;
    REQUIRE(physics->observe_host_jet(to_host(x), host));
    const Jet h = from_host(host), ops = physics->observe_jet(x), truth = physics->observe_jet(x64);
    REQUIRE(h.value.sizes() == ops.value.sizes());
    REQUIRE(h.hessian.sizes() == ops.hessian_or_zeros().sizes());
    // float32 against ATen's float32 ops (sin and cos may differ in the last bit), and both against float64.
    CHECK(relative(h.value, ops.value) <= 1e-6);
    CHECK(relative(h.jacobian, ops.jacobian) <= 1e-6);
    CHECK(relative(h.hessian, ops.hessian_or_zeros()) <= 1e-6);
    CHECK(relative(h.jacobian, truth.jacobian) <= 1e-6);
    CHECK(relative(h.hessian, truth.hessian_or_zeros()) <= 1e-6);
    CHECK(ops.hessian_or_zeros().abs().max().item<double>() > 0);
  }
  // A system without the host ops (MuJoCo's observation is autograd's) says so and writes nothing.
  auto mujoco = make_env("{type: InvertedPendulum-v4, num_envs: 2}");
  HostJet untouched;
  CHECK_FALSE(physics_of(*mujoco)->observe_host_jet(HostJet::variable(std::vector<float>(8, 0.5f).data(), 2, 4), untouched));
  CHECK(untouched.rows == 0);
}

TEST_CASE("HostJet's structure ops keep every slot and refuse what they cannot take", "[host][jets]") {
  const std::vector<float> x{0.1f, -2.0f, 3.5f, 0.7f, 1.2f, -0.4f};
  const HostJet v = HostJet::variable(x.data(), 2, 3);
  const HostJet picked = ops::columns(ops::sin(v), {2, 0});
  CHECK(picked.width == 2);
  CHECK(picked.value[1] == std::sin(0.1f));
  CHECK(picked.jacobian[(0 * 2 + 1) * 3 + 0] == std::cos(0.1f));  // row 0, output 1 = sin x_0: ∂/∂x_0
  CHECK(picked.hessian[((1 * 2 + 0) * 3 + 2) * 3 + 2] == -std::sin(-0.4f));  // row 1, output 0 = sin x_2
  const HostJet joined = ops::cat({picked, v});
  CHECK(joined.width == 5);
  CHECK(joined.value[1 * 5 + 2] == 0.7f);
  CHECK(joined.jacobian[(1 * 5 + 4) * 3 + 2] == 1.0f);
  CHECK_THROWS_AS(ops::columns(v, {3}), std::out_of_range);
  CHECK_THROWS_AS(ops::cat({v, HostJet::variable(x.data(), 3, 2)}), std::invalid_argument);
  CHECK_THROWS(to_host(Jet::variable(at::zeros({2, 2}, at::kDouble))));
}

TEST_CASE("the policy's jet for planning is taken on host memory: the same numbers as the ATen ops, which serve a graph",
          "[host][jets][planning]") {
  at::manual_seed(6);
  for (const std::string id : {"MountainCarContinuous-v0", "Pendulum-v1"}) {
    INFO(id);
    auto env = make_env("{type: " + id + ", num_envs: 4}");
    PPO::Config config;
    ActorCritic nets(config, env->spec(), at::kCPU, physics_of(*env));
    {  // steep, so that the Box clips the mean on some states and not on others
      torch::NoGradGuard no_grad;
      for (auto& p : nets.actor->net->parameters()) p.mul_(4.0);
    }
    const PolicyActor actor(nets);
    const std::int64_t D = 2 * static_cast<std::int64_t>(env->spec().coordinates.size());
    const at::Tensor x = at::randn({64, D}) * 2;
    Jet planned;
    {
      torch::NoGradGuard no_grad;  // as the surrogate's step: host memory
      planned = actor.physical_input_jet(Jet::variable(x));
    }
    const Jet recorded = actor.physical_input_jet(Jet::variable(x));  // the actor's parameters need grad: ATen ops
    REQUIRE(recorded.value.requires_grad());
    const double high = env->spec().action_space.high[0];
    const at::Tensor clipped = recorded.value.detach().abs() >= high;
    CHECK(clipped.any().item<bool>());
    CHECK_FALSE(clipped.all().item<bool>());
    // Clipped rows carry no derivatives either way.
    CHECK(planned.jacobian.index({clipped.squeeze(1)}).abs().max().item<double>() == 0);
    if (id == "MountainCarContinuous-v0") {  // the observation is the state: no sin or cos to round differently
      CHECK(same_bits(planned.value, recorded.value.detach()));
      CHECK(same_bits(planned.jacobian, recorded.jacobian.detach()));
      CHECK(same_bits(planned.hessian, recorded.hessian.detach()));
    } else {
      CHECK(relative(planned.value, recorded.value.detach()) <= 1e-6);
      CHECK(relative(planned.jacobian, recorded.jacobian.detach()) <= 1e-5);
      CHECK(relative(planned.hessian, recorded.hessian.detach()) <= 1e-5);
    }
  }
}
