// The policies' action distributions: log-probabilities, entropy, KL, reparameterised samples.
#include <catch2/catch.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "algorithms/ppo/action_distribution.hpp"

using namespace athletes;

TEST_CASE("Gaussian log-prob, entropy and KL match their closed forms", "[ppo][distributions]") {
  ActionDistribution d;
  d.mean = torch::tensor({{0.5f, -1.0f}});
  d.log_std = torch::tensor({{std::log(2.0f), 0.0f}});
  auto a = torch::tensor({{1.5f, 0.0f}});
  const double expected = (-0.5 * 0.25 - std::log(2.0) - 0.5 * std::log(2 * M_PI)) + (-0.5 - 0.5 * std::log(2 * M_PI));
  CHECK(d.log_prob(a).item<double>() == Approx(expected).epsilon(1e-6));
  CHECK(d.entropy().item<double>() == Approx(1.0 + std::log(2 * M_PI) + std::log(2.0)).epsilon(1e-6));
  CHECK(d.kl(d).item<double>() == Approx(0.0).margin(1e-7));
}

TEST_CASE("Categorical samples follow the probabilities; straight-through samples are one-hot with gradients",
          "[ppo][distributions]") {
  ActionDistribution d;
  d.discrete = true;
  auto logits = torch::log(torch::tensor({{0.7f, 0.2f, 0.1f}})).repeat({20000, 1}).requires_grad_(true);
  d.logits = logits;
  auto g = at::make_generator<at::CPUGeneratorImpl>(3);
  auto counts = torch::bincount(d.sample(g), {}, 3).to(torch::kDouble) / 20000.0;
  CHECK(counts[0].item<double>() == Approx(0.7).margin(0.015));
  CHECK(counts[2].item<double>() == Approx(0.1).margin(0.015));
  auto st = d.rsample_straight_through(g);
  CHECK(torch::equal(st.sum(1), torch::ones({20000})));
  CHECK(((st == 0).logical_or(st == 1)).all().item<bool>());
  auto st_counts = st.sum(0) / 20000.0;
  CHECK(st_counts[1].item<double>() == Approx(0.2).margin(0.015));
  (st * torch::tensor({1.0f, 2.0f, 3.0f})).sum().backward();
  CHECK(logits.grad().abs().sum().item<double>() > 0);  // the relaxed path carries gradient
  // Entropy of a uniform categorical is log n.
  ActionDistribution u;
  u.discrete = true;
  u.logits = torch::zeros({1, 4});
  CHECK(u.entropy().item<double>() == Approx(std::log(4.0)).epsilon(1e-6));
}
