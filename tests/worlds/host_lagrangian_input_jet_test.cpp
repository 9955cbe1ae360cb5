// The network input's jet on host kernels (host_lagrangian_input_jet: host_lagrangian_inputs.hpp
// forward, host_lagrangian_inputs_backward.hpp reverse) against the ATen jets it replaces in
// dreaming: the state's features (angles with and without the raw coordinate, other coordinates,
// velocities, degree-2 products), standardised or not, and the scaled action with none, first or
// first and second derivatives, contracted along the Euler–Lagrange directions. Values and the
// gradients of a random functional in x and in the action's jet, float64.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>
#include <torch/torch.h>

#include "athletes/numerics/batched_matmul.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/host_lagrangian_function.hpp"
#include "worlds/lnn/host_lagrangian_inputs_backward.hpp"

using namespace athletes;

namespace {

struct Case {
  std::vector<bool> is_angle;
  bool raw_angles;
  std::int64_t degree;
};

struct Inputs {
  at::Tensor x, value, jacobian, hessian, mean, inv_std, inverse_scale;
};

// The reference: the jet ops as LNNc composed them before (features, standardisation, the scaled
// action, then the contractions with V).
HostLagrangianInputJet reference(const StateEncoding& enc, const Inputs& in) {
  Jet f = enc.features(Jet::variable(in.x));
  if (in.mean.defined()) f = ops::affine(f, in.inv_std, -in.mean * in.inv_std);
  const std::int64_t D = in.x.size(1), N = D / 2;
  Jet a = Jet::constant(in.value, D);
  if (in.jacobian.defined()) {
    a.jacobian = in.jacobian * in.inverse_scale.view({1, -1, 1});
    if (in.hessian.defined()) a.hessian = in.hessian * in.inverse_scale.view({1, -1, 1, 1});
  }
  const Jet z = ops::cat({f, a});
  const at::Tensor V = euler_lagrange_directions(in.x);
  const at::Tensor H = z.hessian_or_zeros();
  return {z.value, batched_matmul(z.jacobian, V).transpose(1, 2),
          batched_matmul(V.transpose(1, 2).unsqueeze(1), batched_matmul(H, V.unsqueeze(1))), z.jacobian.narrow(2, 0, N)};
}

std::vector<at::Tensor> outputs(const HostLagrangianInputJet& j) { return {j.z, j.tangents, j.curvatures, j.jacobian_q}; }

double max_error(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }

}  // namespace

TEST_CASE("the Lagrangian's input jet on host kernels equals the jet ops', gradients included", "[worlds][lnnc][host][dreaming]") {
  const std::vector<Case> cases{{{true}, true, 2},           // Pendulum: sin, cos, the wrapped angle, products
                                {{true}, false, 1},          // no raw angle, no products
                                {{false, true}, true, 2},    // CartPole: a position and an angle
                                {{true, true}, false, 2},    // Acrobot
                                {{false, false, true}, true, 1}};
  torch::manual_seed(3);
  int checked = 0;
  for (const Case& c : cases)
    for (const bool standardised : {false, true})
      for (const std::int64_t U : {1, 2})
        for (const int derivatives : {0, 1, 2}) {  // the action: constant, with its Jacobian, with its Hessian too
          Coordinates coordinates;
          coordinates.is_angle = c.is_angle;
          coordinates.names.resize(c.is_angle.size(), "q");
          const StateEncoding enc(coordinates, c.raw_angles, c.degree);
          const std::int64_t B = 7, N = enc.n, D = 2 * N, S = enc.size();
          INFO("N " << N << " raw " << c.raw_angles << " degree " << c.degree << " standardised " << standardised << " U " << U
                    << " derivatives " << derivatives);
          const auto f64 = at::TensorOptions().dtype(at::kDouble);
          Inputs in;
          in.x = (4 * at::randn({B, D}, f64)).requires_grad_(true);  // angles beyond ±π: the wrap is exercised
          in.value = at::randn({B, U}, f64).requires_grad_(true);
          if (derivatives >= 1) in.jacobian = at::randn({B, U, D}, f64).requires_grad_(true);
          if (derivatives >= 2) in.hessian = at::randn({B, U, D, D}, f64).requires_grad_(true);
          if (standardised) {
            in.mean = at::randn({S}, f64);
            in.inv_std = at::rand({S}, f64) + 0.5;
          }
          in.inverse_scale = at::rand({U}, f64) + 0.5;
          const HostLagrangianInputJet host =
              host_lagrangian_input_jet(enc, in.mean, in.inv_std, in.x, in.value, in.jacobian, in.hessian, in.inverse_scale);
          const HostLagrangianInputJet ref = reference(enc, in);
          const auto h = outputs(host), r = outputs(ref);
          at::Tensor functional = at::zeros({}, f64);
          at::Tensor functional_ref = at::zeros({}, f64);
          for (std::size_t k = 0; k < h.size(); ++k) {
            REQUIRE(h[k].sizes() == r[k].sizes());
            CHECK(max_error(h[k], r[k]) <= 1e-12 * (1 + r[k].abs().max().item<double>()));
            const at::Tensor w = at::randn(r[k].sizes(), f64);
            functional = functional + (h[k] * w).sum();
            functional_ref = functional_ref + (r[k] * w).sum();
          }
          std::vector<at::Tensor> wrt{in.x, in.value};
          if (in.jacobian.defined()) wrt.push_back(in.jacobian);
          if (in.hessian.defined()) wrt.push_back(in.hessian);
          const auto g = torch::autograd::grad({functional}, wrt);
          const auto g_ref = torch::autograd::grad({functional_ref}, wrt);
          for (std::size_t k = 0; k < wrt.size(); ++k) {
            INFO("gradient " << k);
            CHECK(g_ref[k].abs().max().item<double>() > 0);
            CHECK(max_error(g[k], g_ref[k]) <= 1e-11 * (1 + g_ref[k].abs().max().item<double>()));
          }
          ++checked;
        }
  CHECK(checked == 60);
}

TEST_CASE("the Lagrangian's input jet on host kernels serves float32", "[worlds][lnnc][host][dreaming]") {
  Coordinates coordinates;
  coordinates.is_angle = {false, true};
  coordinates.names = {"x", "theta"};
  const StateEncoding enc(coordinates, true, 2);
  torch::manual_seed(4);
  const std::int64_t B = 9, D = 4, U = 1;
  Inputs in;
  in.x = at::randn({B, D}, at::kDouble).requires_grad_(true);
  in.value = at::randn({B, U}, at::kDouble).requires_grad_(true);
  in.jacobian = at::randn({B, U, D}, at::kDouble).requires_grad_(true);
  in.hessian = at::randn({B, U, D, D}, at::kDouble).requires_grad_(true);
  in.inverse_scale = at::full({U}, 0.5, at::kDouble);
  auto run = [&](at::ScalarType dtype) {
    auto cast = [&](const at::Tensor& t) { return t.defined() ? t.to(dtype) : t; };
    const auto out = outputs(host_lagrangian_input_jet(enc, {}, {}, cast(in.x), cast(in.value), cast(in.jacobian), cast(in.hessian),
                                                       cast(in.inverse_scale)));
    at::Tensor functional = at::zeros({}, at::kDouble);
    for (const auto& o : out) functional = functional + o.to(at::kDouble).sum();
    return std::make_pair(out, torch::autograd::grad({functional}, {in.x, in.value, in.jacobian, in.hessian}));
  };
  const auto [y32, g32] = run(at::kFloat);
  const auto [y64, g64] = run(at::kDouble);
  for (std::size_t k = 0; k < y32.size(); ++k) {
    CHECK(y32[k].scalar_type() == at::kFloat);
    CHECK(max_error(y32[k].to(at::kDouble), y64[k]) <= 1e-5 * (1 + y64[k].abs().max().item<double>()));
  }
  for (std::size_t k = 0; k < g32.size(); ++k) CHECK(max_error(g32[k], g64[k]) <= 1e-5 * (1 + g64[k].abs().max().item<double>()));
}

namespace {

// Both passes with the coordinate count N fixed at compile time (StaticN = N) and read at run time
// (StaticN = 0): every output, bit for bit.
template <class T, int StaticN>
void check_static_count_agrees(const StateEncoding& enc, std::uint32_t seed) {
  const std::int64_t B = 5, N = enc.n, K = N + 1, D = 2 * N, U = 2, S = enc.size(), F = S + U;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  auto random = [&](std::int64_t n) {
    std::vector<T> v(static_cast<std::size_t>(n));
    for (T& e : v) e = static_cast<T>(3 * normal(rng));
    return v;
  };
  const auto x = random(B * D), value = random(B * U), jacobian = random(B * U * D), hessian = random(B * U * D * D);
  const auto mean = random(S), inv_std = random(S), inverse_scale = random(U);
  const auto z_bar = random(B * F), tangents_bar = random(B * K * F), curvatures_bar = random(B * F * K * K), q_bar = random(B * F * N);
  const HostActionJet<T> action{U, value.data(), jacobian.data(), hessian.data(), inverse_scale.data()};
  const HostLagrangianInputsAdjoints<T> bar{z_bar.data(), tangents_bar.data(), curvatures_bar.data(), q_bar.data()};
  auto run = [&](auto count) {
    constexpr int n = decltype(count)::value;
    std::vector<std::vector<T>> out{std::vector<T>(B * F), std::vector<T>(B * K * F), std::vector<T>(B * F * K * K),
                                    std::vector<T>(B * F * N), std::vector<T>(B * D), std::vector<T>(B * U),
                                    std::vector<T>(B * U * D), std::vector<T>(B * U * D * D)};
    host_lagrangian_inputs_for<T, n>(enc, mean.data(), inv_std.data(), x.data(), B, action, out[0].data(), out[1].data(), out[2].data(),
                                     out[3].data());
    host_lagrangian_inputs_backward_for<T, n>(enc, mean.data(), inv_std.data(), x.data(), B, action, bar, out[4].data(), out[5].data(),
                                              out[6].data(), out[7].data());
    return out;
  };
  const auto fixed = run(std::integral_constant<int, StaticN>{}), read = run(std::integral_constant<int, 0>{});
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    INFO("output " << k);
    CHECK(std::memcmp(fixed[k].data(), read[k].data(), sizeof(T) * fixed[k].size()) == 0);
  }
  // And the entry points, which choose the count themselves, give the same.
  std::vector<T> z(B * F), tangents(B * K * F), curvatures(B * F * K * K), q(B * F * N);
  host_lagrangian_inputs<T>(enc, mean.data(), inv_std.data(), x.data(), B, action, z.data(), tangents.data(), curvatures.data(), q.data());
  CHECK(std::memcmp(z.data(), read[0].data(), sizeof(T) * z.size()) == 0);
  CHECK(std::memcmp(curvatures.data(), read[2].data(), sizeof(T) * curvatures.size()) == 0);
}

}  // namespace

TEST_CASE("the input jet's passes give the same bits with the coordinate count fixed at compile time", "[worlds][lnnc][host]") {
  auto encoding = [](std::vector<bool> is_angle, bool raw_angles, std::int64_t degree) {
    Coordinates c;
    c.is_angle = std::move(is_angle);
    c.names.resize(c.is_angle.size(), "q");
    return StateEncoding(c, raw_angles, degree);
  };
  for (const bool raw : {false, true})
    for (const std::int64_t degree : {1, 2}) {
      INFO("raw angles " << raw << " degree " << degree);
      check_static_count_agrees<float, 1>(encoding({true}, raw, degree), 1);
      check_static_count_agrees<double, 1>(encoding({false}, raw, degree), 2);
      check_static_count_agrees<float, 2>(encoding({false, true}, raw, degree), 3);
      check_static_count_agrees<double, 2>(encoding({true, true}, raw, degree), 4);
      check_static_count_agrees<float, 3>(encoding({true, false, true}, raw, degree), 5);
    }
}
