// batched_matmul equals at::matmul — values and gradients — on every path it takes: a 2-D left
// operand folded into one product, small per-sample products elementwise, large ones by matmul,
// and broadcast batch dimensions.
#include <catch2/catch.hpp>

#include <ATen/ATen.h>
#include <torch/torch.h>

#include <vector>

#include "athletes/numerics/batched_matmul.hpp"

TEST_CASE("batched_matmul equals matmul in value and gradient on every path", "[jet][batched_matmul]") {
  struct Shapes {
    std::vector<std::int64_t> a, b;
  };
  for (const Shapes& s : {Shapes{{5, 7}, {9, 7, 3}},             // W @ batch: folded
                          Shapes{{9, 3, 40}, {9, 40, 3}},        // J diag Jᵀ: elementwise
                          Shapes{{9, 1, 12}, {9, 12, 16}},       // a row per sample
                          Shapes{{9, 4, 6, 6}, {9, 1, 6, 3}},    // broadcast batch
                          Shapes{{9, 20, 30}, {9, 30, 20}},      // large per sample: matmul
                          Shapes{{9, 6, 5}, {5, 4}}}) {          // 2-D right operand
    CAPTURE(s.a, s.b);
    auto a = torch::randn(s.a, torch::kDouble).requires_grad_(true);
    auto b = torch::randn(s.b, torch::kDouble).requires_grad_(true);
    const at::Tensor ours = athletes::batched_matmul(a, b), reference = at::matmul(a, b);
    REQUIRE(ours.sizes() == reference.sizes());
    CHECK(at::allclose(ours, reference, 1e-12, 1e-12));
    const at::Tensor w = torch::randn(reference.sizes(), torch::kDouble);
    auto g_ours = torch::autograd::grad({(ours * w).sum()}, {a, b});
    auto g_ref = torch::autograd::grad({(reference * w).sum()}, {a, b});
    CHECK(at::allclose(g_ours[0], g_ref[0], 1e-12, 1e-12));
    CHECK(at::allclose(g_ours[1], g_ref[1], 1e-12, 1e-12));
  }
}
