#pragma once
// Jets (jet.hpp) of a batch on host memory in float32, for code that needs no autograd graph.
// Planning evaluates the policy's jet at every imagined state — 32 rows a step, 800 steps an
// iteration in the default LBPO run — and there the ~30 small ATen operators the observation's jet
// ops cost (25 µs a step) outweigh its arithmetic many times over. The ops carry Jet's names, so
// the template a system writes its observation in once serves tensors, jets and these.
#include <cstdint>
#include <vector>

namespace athletes {

struct HostJet {
  std::int64_t rows = 0, width = 0, inputs = 0;
  std::vector<float> value;     // [rows, width]
  std::vector<float> jacobian;  // [rows, width, inputs]
  std::vector<float> hessian;   // [rows, width, inputs, inputs] (zeros where the jet is affine)

  HostJet() = default;
  HostJet(std::int64_t rows, std::int64_t width, std::int64_t inputs);
  /// The inputs themselves, x [rows, inputs] row-major: J = I, H = 0.
  static HostJet variable(const float* x, std::int64_t rows, std::int64_t inputs);
};

namespace ops {

HostJet columns(const HostJet& x, const std::vector<std::int64_t>& index);
HostJet sin(const HostJet& x);
HostJet cos(const HostJet& x);
HostJet cat(const std::vector<HostJet>& xs);

}  // namespace ops
}  // namespace athletes
