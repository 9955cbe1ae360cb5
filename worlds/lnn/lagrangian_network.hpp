#pragma once
// The Lagrangian L(q, q̇, a) as a network (thesis §3.1.3, Fig. 3.3): an ensemble of members of
// the block architecture or plain MLPs, each summing K Lagrangian heads; plus c|q̇|² when
// regularised. One forward definition serves tensors and jets, so the Euler–Lagrange terms come
// from the same code as L's value; the plain MLP also has its terms in closed form
// (mlp_lagrangian.hpp). LNNc (lnnc.cpp) turns the terms into q̇̇ and steps the state.
#include <cstdint>
#include <string>
#include <vector>

#include "athletes/config/types.hpp"
#include "worlds/common/networks.hpp"
#include "worlds/lnn/euler_lagrange.hpp"

namespace athletes {

ATHLETES_ENUM(LagrangianArchitecture, blocks, mlp)

class LagrangianNetwork {
 public:
  struct Shape {
    LagrangianArchitecture architecture = LagrangianArchitecture::blocks;
    std::vector<std::int64_t> hidden;
    Activation activation = Activation::softplus;  // of the mlp architecture
    std::int64_t num_lagrangians = 1000;
    std::int64_t ensemble = 1;
    std::int64_t se_ratio = 4;
    double dropout = 0;
    double velocity_regularizer = 0;  // c in + c|q̇|²
  };

  LagrangianNetwork() = default;
  /// Registers the members' parameters in `owner` (member0, member1, ...), drawn from `gen`.
  LagrangianNetwork(ParameterTree& owner, std::int64_t inputs, std::int64_t coordinates, const Shape& shape,
                    at::Generator& gen);

  /// L [B, 1] from the network input `in` (features of x, the scaled action) and the state x.
  template <class V>
  V operator()(const V& in, const V& x, const ForwardMode& mode) const {
    V L = member(0, in, mode);
    for (std::size_t m = 1; m < members(); ++m) L = ops::add(L, member(m, in, mode));
    if (members() > 1) L = ops::scale(L, 1.0 / static_cast<double>(members()));
    if (shape_.velocity_regularizer > 0) {
      std::vector<std::int64_t> v;
      for (std::int64_t i = 0; i < n_; ++i) v.push_back(n_ + i);
      L = ops::add(L, ops::scale(ops::sum_features(ops::square(ops::columns(x, v))), shape_.velocity_regularizer));
    }
    return L;
  }

  /// The Euler–Lagrange terms for the jet of the input `in` at the states x. The plain MLP's in
  /// closed form (contracted with the output first, in the N + 1 directions the equation needs);
  /// otherwise from L's dense jet.
  LagrangianTerms terms(const Jet& in, const Jet& x, const ForwardMode& mode) const;

  /// −L: the same motion; LNNc starts from the sign under which M is positive definite.
  void negate();

  const Shape& shape() const { return shape_; }
  /// The members of the `mlp` architecture (empty for `blocks`).
  const std::vector<Mlp>& mlps() const { return mlps_; }

 private:
  std::size_t members() const { return static_cast<std::size_t>(shape_.ensemble); }
  // One member's K Lagrangians summed. Summing K linear heads is one head with summed weights,
  // so the sum is collapsed before the output layer (the gradient still reaches every head).
  template <class V>
  V member(std::size_t m, const V& in, const ForwardMode& mode) const {
    const Dense& out = shape_.architecture == LagrangianArchitecture::blocks ? blocks_[m].output : mlps_[m].layers.back();
    const Dense summed{out.W.sum(0, true), out.b.sum(0, true)};
    V h = in;
    if (shape_.architecture == LagrangianArchitecture::blocks) {
      for (const auto& b : blocks_[m].blocks) h = b(h, mode);
    } else {
      const Mlp& net = mlps_[m];
      for (std::size_t i = 0; i + 1 < net.layers.size(); ++i) h = activate(net.layers[i](h), net.activation);
    }
    return summed(h);
  }

  Shape shape_;
  std::int64_t n_ = 0;
  std::vector<BlockStack> blocks_;
  std::vector<Mlp> mlps_;
};

}  // namespace athletes
