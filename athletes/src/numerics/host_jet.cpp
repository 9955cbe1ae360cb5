#include "athletes/numerics/host_jet.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace athletes {

HostJet::HostJet(std::int64_t rows_, std::int64_t width_, std::int64_t inputs_)
    : rows(rows_), width(width_), inputs(inputs_), value(static_cast<std::size_t>(rows_ * width_)),
      jacobian(static_cast<std::size_t>(rows_ * width_ * inputs_)), hessian(static_cast<std::size_t>(rows_ * width_ * inputs_ * inputs_)) {}

HostJet HostJet::variable(const float* x, std::int64_t rows, std::int64_t inputs) {
  HostJet j(rows, inputs, inputs);
  for (std::int64_t b = 0; b < rows; ++b)
    for (std::int64_t i = 0; i < inputs; ++i) {
      j.value[b * inputs + i] = x[b * inputs + i];
      j.jacobian[(b * inputs + i) * inputs + i] = 1.0f;
    }
  return j;
}

namespace ops {
namespace {

// v' = g(v), J' = g'(v) J, H' = g'(v) H + g''(v) J ⊗ J — Jet's pointwise rule, term by term in
// its order (g1 · H first, then the outer product's g2 · J_k · J_l added).
template <class G>
HostJet pointwise(const HostJet& x, G&& derivatives) {
  HostJet y(x.rows, x.width, x.inputs);
  const std::int64_t D = x.inputs;
  for (std::int64_t e = 0; e < x.rows * x.width; ++e) {
    float g = 0, g1 = 0, g2 = 0;
    derivatives(x.value[e], g, g1, g2);
    y.value[e] = g;
    const float* J = &x.jacobian[e * D];
    const float* H = &x.hessian[e * D * D];
    for (std::int64_t k = 0; k < D; ++k) y.jacobian[e * D + k] = g1 * J[k];
    for (std::int64_t k = 0; k < D; ++k)
      for (std::int64_t l = 0; l < D; ++l) y.hessian[(e * D + k) * D + l] = g1 * H[k * D + l] + g2 * (J[k] * J[l]);
  }
  return y;
}

// Feature `from` of x's row-major features, with its derivatives, into feature `to` of y.
void copy_feature(const HostJet& x, std::int64_t from, HostJet& y, std::int64_t to) {
  const std::int64_t D = x.inputs;
  y.value[to] = x.value[from];
  std::copy_n(&x.jacobian[from * D], D, &y.jacobian[to * D]);
  std::copy_n(&x.hessian[from * D * D], D * D, &y.hessian[to * D * D]);
}

}  // namespace

HostJet columns(const HostJet& x, const std::vector<std::int64_t>& index) {
  const std::int64_t C = static_cast<std::int64_t>(index.size()), D = x.inputs;
  HostJet y(x.rows, C, D);
  for (const std::int64_t i : index)
    if (i < 0 || i >= x.width) throw std::out_of_range("HostJet columns: column " + std::to_string(i) + " of " + std::to_string(x.width));
  for (std::int64_t b = 0; b < x.rows; ++b)
    for (std::int64_t c = 0; c < C; ++c) copy_feature(x, b * x.width + index[static_cast<std::size_t>(c)], y, b * C + c);
  return y;
}

HostJet sin(const HostJet& x) {
  return pointwise(x, [](float v, float& g, float& g1, float& g2) {
    g = std::sin(v);
    g1 = std::cos(v);
    g2 = -g;
  });
}

HostJet cos(const HostJet& x) {
  return pointwise(x, [](float v, float& g, float& g1, float& g2) {
    g = std::cos(v);
    g1 = -std::sin(v);
    g2 = -g;
  });
}

HostJet cat(const std::vector<HostJet>& xs) {
  if (xs.empty()) throw std::invalid_argument("cat of no host jets");
  const std::int64_t B = xs.front().rows, D = xs.front().inputs;
  std::int64_t W = 0;
  for (const auto& x : xs) {
    if (x.rows != B || x.inputs != D) throw std::invalid_argument("HostJet cat: jets of different rows or inputs");
    W += x.width;
  }
  HostJet y(B, W, D);
  for (std::int64_t b = 0; b < B; ++b) {
    std::int64_t c0 = 0;
    for (const auto& x : xs) {
      for (std::int64_t c = 0; c < x.width; ++c) copy_feature(x, b * x.width + c, y, b * W + c0 + c);
      c0 += x.width;
    }
  }
  return y;
}

}  // namespace ops
}  // namespace athletes
