// The LNNc host kernels' copies per instruction set (worlds/lnn/host_lagrangian_kernels.cpp):
// the AVX-512 copy computes what the baseline copy computes, bit for bit, in every entry point
// (the fit step, the model's step and its reverse pass, an integrator stage and its reverse pass
// to the parameters), float32 and float64, both activations and integrators, on widths and row
// counts that leave vector tails; and the process runs the best copy its CPU supports. Also the
// entry points in blocks of rows against one batch (to rounding: the products' and ATen's kernels
// treat a batch's last rows and elements apart).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cstdlib>
#include <limits>

#include "worlds/lnn/host_lagrangian_fit.hpp"

using namespace athletes;

namespace {

// A problem's inputs and parameters drawn at random: the copies are compared with each other, so
// the numbers need not come from a physical model (M is kept away from singular by the
// velocity regulariser).
struct RandomProblem {
  HostLagrangianProblem problem;
  at::Tensor z, tangents, curvatures, jacobian_q, x, x_next, scale, angles, head;
  std::vector<at::Tensor> W, b;

  RandomProblem(at::ScalarType dtype, Activation activation, Integrator integrator, std::uint64_t seed) {
    const std::int64_t B = 37, N = 2, K = N + 1, F = 7;
    const std::vector<std::int64_t> widths{F, 19, 13};
    torch::manual_seed(seed);
    const auto o = at::TensorOptions().dtype(dtype);
    problem.rows = B, problem.features = F, problem.coordinates = N, problem.activation = activation, problem.integrator = integrator;
    problem.dt = 0.05, problem.mass_regularizer = 1e-3, problem.velocity_regularizer = 0.05, problem.mass_penalty = 10.0;
    problem.huber_delta = 1.0;
    z = at::randn({B, F}, o), tangents = at::randn({B, K, F}, o), curvatures = at::randn({B, F, K, K}, o) * 0.1;
    jacobian_q = at::randn({B, F, N}, o), x = at::randn({B, 2 * N}, o), x_next = x + 0.1 * at::randn({B, 2 * N}, o);
    scale = at::rand({2 * N}, o) + 0.5, angles = at::arange(2 * N) == 0;  // q_0 an angle: its error wrapped
    for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
      W.push_back(at::randn({widths[l + 1], widths[l]}, o) / std::sqrt(static_cast<double>(widths[l])));
      b.push_back(at::randn({widths[l + 1]}, o) * 0.1);
    }
    head = at::randn({widths.back()}, o) * 0.3;
  }

  template <class T>
  std::vector<HostLagrangianLayer<T>> layers(std::vector<at::Tensor>* grads = nullptr) const {
    std::vector<HostLagrangianLayer<T>> out;
    for (std::size_t l = 0; l < W.size(); ++l) {
      T *gW = nullptr, *gb = nullptr;
      if (grads) {
        grads->push_back(at::zeros_like(W[l])), gW = grads->back().data_ptr<T>();
        grads->push_back(at::zeros_like(b[l])), gb = grads->back().data_ptr<T>();
      }
      out.push_back({W[l].data_ptr<T>(), b[l].data_ptr<T>(), W[l].size(0), W[l].size(1), gW, gb});
    }
    return out;
  }
  template <class T>
  HostLagrangianInputs<T> inputs() const {
    return {z.data_ptr<T>(),      tangents.data_ptr<T>(), curvatures.data_ptr<T>(), jacobian_q.data_ptr<T>(),
            x.data_ptr<T>(),      x_next.data_ptr<T>(),   scale.data_ptr<T>(),      angles.data_ptr<bool>()};
  }

  // Every entry point's outputs on the copy `isa`, flattened into one tensor (the fit's loss,
  // penalty and counts first).
  template <class T>
  at::Tensor run(HostLagrangianIsa isa) const {
    HostLagrangianProblem p = problem;
    p.isa = isa;
    std::vector<at::Tensor> parts;
    {  // the fit step
      std::vector<at::Tensor> grads;
      const auto hidden = layers<T>(&grads);
      at::Tensor grad_head = at::zeros_like(head);
      const HostLagrangianResult r = host_lagrangian_fit<T>(p, inputs<T>(), hidden, head.data_ptr<T>(), grad_head.data_ptr<T>());
      REQUIRE(r.finite);
      parts.push_back(at::tensor({r.loss, r.penalty, static_cast<double>(r.indefinite)}, at::kDouble));
      for (const auto& g : grads) parts.push_back(g.reshape(-1).to(at::kDouble));
      parts.push_back(grad_head.to(at::kDouble));
    }
    auto adjoints = [&](std::vector<at::Tensor>& out) {
      // Zeros: a stage's reverse pass leaves x̄ alone.
      for (const at::Tensor& t : {z, tangents, curvatures, jacobian_q, x}) out.push_back(at::zeros_like(t));
      return HostLagrangianInputAdjoints<T>{out[0].data_ptr<T>(), out[1].data_ptr<T>(), out[2].data_ptr<T>(), out[3].data_ptr<T>(),
                                            out[4].data_ptr<T>()};
    };
    {  // the model's step and its reverse pass
      at::Tensor y = at::empty_like(x);
      REQUIRE(host_lagrangian_step<T>(p, inputs<T>(), layers<T>(), head.data_ptr<T>(), y.data_ptr<T>()));
      const at::Tensor y_bar = at::sin(at::arange(y.numel(), y.options()).reshape(y.sizes()));
      std::vector<at::Tensor> bars;
      REQUIRE(host_lagrangian_step_backward<T>(p, inputs<T>(), layers<T>(), head.data_ptr<T>(), y_bar.data_ptr<T>(), adjoints(bars)));
      parts.push_back(y.reshape(-1).to(at::kDouble));
      for (const auto& t : bars) parts.push_back(t.reshape(-1).to(at::kDouble));
    }
    {  // an integrator stage, kept, and its reverse pass to the inputs and the parameters
      at::Tensor qdd = at::empty({p.rows, p.coordinates}, z.options());
      std::unique_ptr<HostLagrangianStepRecord> record;
      const HostLagrangianStage s =
          host_lagrangian_accelerations<T>(p, inputs<T>(), layers<T>(), head.data_ptr<T>(), qdd.data_ptr<T>(), true, &record);
      const at::Tensor qdd_bar = at::cos(at::arange(qdd.numel(), qdd.options()).reshape(qdd.sizes()));
      std::vector<at::Tensor> bars, grads;
      const auto hidden = layers<T>(&grads);
      at::Tensor grad_head = at::zeros_like(head);
      host_lagrangian_accelerations_backward<T>(p, inputs<T>(), hidden, head.data_ptr<T>(), qdd_bar.data_ptr<T>(), 0.7, adjoints(bars),
                                                grad_head.data_ptr<T>(), record.get());
      parts.push_back(at::tensor({s.penalty, static_cast<double>(s.indefinite), static_cast<double>(s.failed)}, at::kDouble));
      parts.push_back(qdd.reshape(-1).to(at::kDouble));
      for (const auto& t : bars) parts.push_back(t.reshape(-1).to(at::kDouble));
      for (const auto& g : grads) parts.push_back(g.reshape(-1).to(at::kDouble));
      parts.push_back(grad_head.to(at::kDouble));
    }
    return at::cat(parts);
  }
};

}  // namespace

TEST_CASE("the LNNc host kernels' AVX-512 copy computes the baseline copy's numbers bit for bit", "[worlds][lnnc][host]") {
  if (!host_lagrangian_isa_supported(HostLagrangianIsa::avx512)) {
    WARN("this CPU has no AVX-512 (x86-64-v4): only the baseline copy runs here");
    return;
  }
  for (const auto dtype : {at::kFloat, at::kDouble})
    for (const Activation activation : {Activation::softplus, Activation::tanh})
      for (const Integrator integrator : {Integrator::semi_implicit_euler, Integrator::euler}) {
        INFO(c10::toString(dtype) << ", " << config::name_of(activation) << ", " << config::name_of(integrator));
        const RandomProblem problem(dtype, activation, integrator, 11);
        const at::Tensor baseline = dtype == at::kFloat ? problem.run<float>(HostLagrangianIsa::baseline)
                                                        : problem.run<double>(HostLagrangianIsa::baseline);
        const at::Tensor avx512 = dtype == at::kFloat ? problem.run<float>(HostLagrangianIsa::avx512)
                                                      : problem.run<double>(HostLagrangianIsa::avx512);
        REQUIRE(baseline.isfinite().all().item<bool>());
        CHECK(baseline.abs().sum().item<double>() > 0);
        const at::Tensor differs = (baseline != avx512).nonzero();
        INFO(differs.size(0) << " of " << baseline.numel() << " numbers differ; the largest by "
                             << (baseline - avx512).abs().max().item<double>());
        CHECK(differs.size(0) == 0);
      }
}

TEST_CASE("the LNNc host kernels run the best copy the CPU supports unless ATHLETES_LNN_KERNELS names one", "[worlds][lnnc][host]") {
  const char* asked = std::getenv("ATHLETES_LNN_KERNELS");
  const HostLagrangianIsa best =
      host_lagrangian_isa_supported(HostLagrangianIsa::avx512) ? HostLagrangianIsa::avx512 : HostLagrangianIsa::baseline;
  if (!asked) CHECK(host_lagrangian_isa() == best);
  else CHECK(host_lagrangian_isa() == (std::string(asked) == "baseline" ? HostLagrangianIsa::baseline : HostLagrangianIsa::avx512));
  CHECK(HostLagrangianProblem{}.isa == host_lagrangian_isa());
}

TEST_CASE("the LNNc host fit in blocks of rows gives the one-batch fit's loss and gradients", "[worlds][lnnc][host]") {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    INFO(c10::toString(dtype));
    const RandomProblem random(dtype, Activation::softplus, Integrator::semi_implicit_euler, 5);
    // The fit's loss, penalty, count and gradients with `block_rows` (gradients start from ones:
    // the fit adds to them).
    auto fit = [&](std::int64_t block_rows, const RandomProblem& r) {
      HostLagrangianProblem p = r.problem;
      p.block_rows = block_rows;
      std::vector<at::Tensor> grads;
      auto run = [&](auto zero) {
        using T = decltype(zero);
        const auto hidden = r.layers<T>(&grads);
        for (auto& g : grads) g.fill_(1);
        grads.push_back(at::ones_like(r.head));
        return host_lagrangian_fit<T>(p, r.inputs<T>(), hidden, r.head.data_ptr<T>(), grads.back().data_ptr<T>());
      };
      const HostLagrangianResult result = dtype == at::kFloat ? run(0.0f) : run(0.0);
      std::vector<at::Tensor> flat{at::tensor({result.loss, result.penalty, static_cast<double>(result.indefinite)}, at::kDouble)};
      for (const auto& g : grads) flat.push_back(g.reshape(-1).to(at::kDouble));
      return std::make_pair(result, at::cat(flat));
    };
    const auto [whole_result, whole] = fit(0, random);  // 37 rows: one block
    REQUIRE(whole_result.finite);
    CHECK(whole_result.penalty > 0);  // the penalty's rows are in the comparison
    for (const std::int64_t rows : {1, 8, 36}) {
      INFO(rows << " rows a block");
      const auto [result, blocks] = fit(rows, random);
      REQUIRE(result.finite);
      const double tolerance = dtype == at::kFloat ? 1e-6 : 1e-12;
      CHECK(std::abs(result.loss - whole_result.loss) <= tolerance * whole_result.loss);
      CHECK(std::abs(result.penalty - whole_result.penalty) <= tolerance * whole_result.penalty);
      CHECK(result.indefinite == whole_result.indefinite);
      const double scale = (whole.slice(0, 3) - 1).abs().max().item<double>();
      CHECK((blocks - whole).abs().max().item<double>() <= (dtype == at::kFloat ? 1e-5 : 1e-12) * scale);
    }
    // A non-finite target in the last block: nothing reaches the gradients, as with one batch.
    RandomProblem broken = random;
    broken.x_next = random.x_next.clone();
    broken.x_next[broken.problem.rows - 1][0] = std::numeric_limits<double>::quiet_NaN();
    for (const std::int64_t rows : {0, 8}) {
      const auto [result, grads] = fit(rows, broken);
      CHECK_FALSE(result.finite);
      CHECK((grads.slice(0, 3) == 1).all().item<bool>());
    }
  }
}

TEST_CASE("the LNNc host step and an unkept stage give the one-batch numbers in blocks of rows, forward and reverse", "[worlds][lnnc][host]") {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    INFO(c10::toString(dtype));
    const RandomProblem random(dtype, Activation::softplus, Integrator::semi_implicit_euler, 9);
    // x', the step's adjoints, q̈ and the stage's counts and penalty, the stage's adjoints and
    // parameter gradients, with `block_rows` (no record: the stage's backward evaluates again).
    auto outputs = [&](std::int64_t block_rows) {
      HostLagrangianProblem p = random.problem;
      p.block_rows = block_rows;
      std::vector<at::Tensor> parts;
      auto run = [&](auto zero) {
        using T = decltype(zero);
        auto adjoints = [&](std::vector<at::Tensor>& out) {
          for (const at::Tensor& t : {random.z, random.tangents, random.curvatures, random.jacobian_q, random.x})
            out.push_back(at::zeros_like(t));
          return HostLagrangianInputAdjoints<T>{out[0].data_ptr<T>(), out[1].data_ptr<T>(), out[2].data_ptr<T>(),
                                                out[3].data_ptr<T>(), out[4].data_ptr<T>()};
        };
        at::Tensor y = at::empty_like(random.x);
        REQUIRE(host_lagrangian_step<T>(p, random.inputs<T>(), random.layers<T>(), random.head.data_ptr<T>(), y.data_ptr<T>()));
        const at::Tensor y_bar = at::sin(at::arange(y.numel(), y.options()).reshape(y.sizes()));
        std::vector<at::Tensor> bars;
        REQUIRE(host_lagrangian_step_backward<T>(p, random.inputs<T>(), random.layers<T>(), random.head.data_ptr<T>(),
                                                 y_bar.data_ptr<T>(), adjoints(bars)));
        at::Tensor qdd = at::empty({p.rows, p.coordinates}, random.z.options());
        const HostLagrangianStage s = host_lagrangian_accelerations<T>(p, random.inputs<T>(), random.layers<T>(),
                                                                       random.head.data_ptr<T>(), qdd.data_ptr<T>(), true);
        const at::Tensor qdd_bar = at::cos(at::arange(qdd.numel(), qdd.options()).reshape(qdd.sizes()));
        std::vector<at::Tensor> stage_bars, grads;
        const auto hidden = random.layers<T>(&grads);
        at::Tensor grad_head = at::zeros_like(random.head);
        host_lagrangian_accelerations_backward<T>(p, random.inputs<T>(), hidden, random.head.data_ptr<T>(), qdd_bar.data_ptr<T>(), 0.7,
                                                  adjoints(stage_bars), grad_head.data_ptr<T>());
        parts.push_back(at::tensor({s.penalty, static_cast<double>(s.indefinite), static_cast<double>(s.failed)}, at::kDouble));
        for (const at::Tensor& t : {y, qdd, grad_head}) parts.push_back(t.reshape(-1).to(at::kDouble));
        for (const auto* list : {&bars, &stage_bars, &grads})
          for (const auto& t : *list) parts.push_back(t.reshape(-1).to(at::kDouble));
      };
      dtype == at::kFloat ? run(0.0f) : run(0.0);
      return parts;
    };
    const std::vector<at::Tensor> whole = outputs(0);  // 37 rows: one block
    CHECK(whole[0][0].item<double>() > 0);  // the penalty's rows are in the comparison
    for (const std::int64_t rows : {1, 8, 36}) {
      const std::vector<at::Tensor> blocks = outputs(rows);
      REQUIRE(blocks.size() == whole.size());
      for (std::size_t i = 0; i < whole.size(); ++i) {
        // Each output to rounding at its own scale: float32's rounding, which differs where the
        // products and ATen's kernels treat a block's last rows apart, is amplified by the random
        // M's conditioning (up to 2.4e-5 of the scale measured for one-row blocks).
        INFO(rows << " rows a block, output " << i);
        REQUIRE(whole[i].isfinite().all().item<bool>());
        const double scale = std::max(1.0, whole[i].abs().max().item<double>());
        CHECK((blocks[i] - whole[i]).abs().max().item<double>() <= (dtype == at::kFloat ? 1e-4 : 1e-12) * scale);
      }
    }
  }
}
