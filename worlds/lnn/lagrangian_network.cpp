#include "worlds/lnn/lagrangian_network.hpp"

#include <ATen/ATen.h>

#include "worlds/lnn/mlp_lagrangian.hpp"

namespace athletes {

LagrangianNetwork::LagrangianNetwork(ParameterTree& owner, std::int64_t inputs, std::int64_t coordinates, const Shape& shape,
                                     at::Generator& gen)
    : shape_(shape), n_(coordinates) {
  for (std::int64_t m = 0; m < shape.ensemble; ++m) {
    const std::string name = "member" + std::to_string(m);
    if (shape.architecture == LagrangianArchitecture::blocks)
      blocks_.emplace_back(owner, name, inputs, shape.hidden, shape.num_lagrangians, shape.se_ratio, shape.dropout, gen);
    else
      mlps_.emplace_back(owner, name, inputs, shape.hidden, shape.num_lagrangians, shape.activation, gen);
  }
}

LagrangianTerms LagrangianNetwork::terms(const Jet& in, const Jet& x, const ForwardMode& mode) const {
  const bool dropout = mode.training && shape_.dropout > 0;
  if (shape_.architecture != LagrangianArchitecture::mlp || dropout) return lagrangian_terms((*this)(in, x, mode), n_);
  // With one coordinate N + 1 = 2N: the plain closed form then saves building the directions.
  const bool directional = n_ > 1;
  const at::Tensor directions = directional ? euler_lagrange_directions(x.value) : at::Tensor();
  Derivatives sum;
  for (const auto& net : mlps_) {
    const Dense& out = net.layers.back();
    const Dense head{out.W.sum(0, true), out.b.sum(0, true)};
    Derivatives d = directional ? mlp_scalar_directional(net, head, in, directions) : mlp_scalar_derivatives(net, head, in);
    sum.gradient = sum.gradient.defined() ? sum.gradient + d.gradient : d.gradient;
    sum.hessian = sum.hessian.defined() ? sum.hessian + d.hessian : d.hessian;
  }
  const double count = static_cast<double>(mlps_.size());
  if (count > 1) {
    sum.gradient = sum.gradient / count;
    sum.hessian = sum.hessian / count;
  }
  LagrangianTerms t = directional ? lagrangian_terms_directional(sum, n_) : lagrangian_terms(sum, n_);
  if (shape_.velocity_regularizer > 0)  // c|q̇|²: 2c on M's diagonal
    t.mass = t.mass + 2 * shape_.velocity_regularizer * at::eye(n_, t.mass.options());
  return t;
}

namespace {
void negate_dense(const Dense& d) {
  d.W.neg_();
  d.b.neg_();
}
}  // namespace

void LagrangianNetwork::negate() {
  for (auto& m : mlps_) negate_dense(m.layers.back());
  for (auto& m : blocks_) negate_dense(m.output);
}

}  // namespace athletes
