#include "athletes/policy_export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace athletes {
namespace {

std::string literal(float v) {
  // Nine significant digits give every float32 back exactly.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

void array(std::ostringstream& out, const std::string& name, const std::vector<float>& values) {
  out << "inline constexpr float " << name << "[" << values.size() << "] = {";
  for (std::size_t i = 0; i < values.size(); ++i) out << (i % 8 == 0 ? "\n    " : " ") << literal(values[i]) << ",";
  out << "\n};\n";
}

// torch's definitions (LeakyReLU slope 0.01, ELU α 1, Softplus β 1 threshold 20), in float.
const char* activation_body(Activation a) {
  switch (a) {
    case Activation::tanh: return "";  // tanh_float, a layer at a time
    case Activation::relu: return "return x > 0.0f ? x : 0.0f;";
    case Activation::leaky_relu: return "return x > 0.0f ? x : 0.01f * x;";
    case Activation::softplus: return "return x > 20.0f ? x : std::log1p(std::exp(x));";
    case Activation::elu: return "return x > 0.0f ? x : std::expm1(x);";
  }
  return "";
}

// tanh in float without libm: this machine's tanhf costs ~35 ns, more than a 64-wide layer's
// products. Cephes' tanhf -- an odd polynomial below 0.625, 1 − 2/(e^{2|x|} + 1) above with
// Cephes' expf, |x| capped at 10 where tanh is 1 in float -- within 7.5e-8 of tanh (measured over
// [−20, 20] in steps of 1e-5); NaN stays NaN. Written for a whole layer in two passes without a
// branch whose arms compute (both branches into arrays, then a select; the cap an integer
// minimum on the bits), so that compilers vectorise it under the default -ftrapping-math:
// GCC 12 at -O2 and -O3 does, both loops.
constexpr const char* kTanhFloat = R"(
inline float exp_of_positive(float x) {  // Cephes expf for 0 <= x <= 20
  const float t = x * 1.44269504088896341f;
  const int n = static_cast<int>(t + 0.5f);
  const float r = (x - static_cast<float>(n) * 0.693359375f) - static_cast<float>(n) * -2.12194440e-4f;
  const float p = ((((((1.9875691500e-4f * r + 1.3981999507e-3f) * r + 8.3334519073e-3f) * r + 4.1665795894e-2f) * r +
                     1.6666665459e-1f) * r + 5.0000001201e-1f) * (r * r) + r) + 1.0f;
  const std::int32_t bits = (n + 127) << 23;  // 2^n
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

template <std::size_t N>
inline void tanh_float(float* y) {
  float small[N], large[N];
  for (std::size_t o = 0; o < N; ++o) {
    const float x = y[o], x2 = x * x;
    small[o] = ((((-5.70498872745e-3f * x2 + 2.06390887954e-2f) * x2 - 5.37397155531e-2f) * x2 + 1.33314422036e-1f) * x2 -
                3.33332819422e-1f) * x2 * x + x;
    const float z = std::fabs(x);
    std::int32_t bits;  // min(|x|, 10) on the bits (non-negative floats order as integers)
    std::memcpy(&bits, &z, sizeof bits);
    bits = bits < 0x41200000 ? bits : 0x41200000;
    float capped;
    std::memcpy(&capped, &bits, sizeof capped);
    large[o] = std::copysign(1.0f - 2.0f / (exp_of_positive(capped + capped) + 1.0f), x);
  }
  for (std::size_t o = 0; o < N; ++o) y[o] = !(std::fabs(y[o]) >= 0.625f) ? small[o] : large[o];  // NaN: small, NaN
}
)";

}  // namespace

void validate(const DensePolicy& p) {
  if (p.layers.empty()) throw std::invalid_argument("the policy has no layers");
  for (std::size_t l = 0; l < p.layers.size(); ++l) {
    const auto& L = p.layers[l];
    const std::string where = "layer " + std::to_string(l) + ": ";
    if (L.inputs <= 0 || L.outputs <= 0) throw std::invalid_argument(where + "empty");
    if (static_cast<std::int64_t>(L.weight.size()) != L.inputs * L.outputs || static_cast<std::int64_t>(L.bias.size()) != L.outputs)
      throw std::invalid_argument(where + "weights of the wrong size");
    if (l > 0 && L.inputs != p.layers[l - 1].outputs) throw std::invalid_argument(where + "does not take the previous layer's outputs");
    for (float v : L.weight)
      if (!std::isfinite(v)) throw std::invalid_argument(where + "a weight is not finite (the run diverged?)");
    for (float v : L.bias)
      if (!std::isfinite(v)) throw std::invalid_argument(where + "a bias is not finite (the run diverged?)");
  }
  if (p.output == DensePolicy::Output::clipped_mean &&
      (static_cast<std::int64_t>(p.low.size()) != p.output_size() || p.high.size() != p.low.size()))
    throw std::invalid_argument("the action box does not match the policy's outputs");
  if (!p.observation_shift.empty() &&
      (static_cast<std::int64_t>(p.observation_shift.size()) != p.observation_size() ||
       p.observation_scale.size() != p.observation_shift.size()))
    throw std::invalid_argument("the observation normaliser does not match the policy's inputs");
}

std::string policy_header(const DensePolicy& p, const std::string& name, const std::string& source) {
  validate(p);
  const bool discrete = p.output == DensePolicy::Output::argmax;
  std::int64_t widest = 0;
  for (const auto& L : p.layers) widest = std::max({widest, L.inputs, L.outputs});
  std::ostringstream out;
  out << "// Generated by `athletes export` from " << source << ": do not edit.\n"
      << "// The deterministic policy of " << p.environment << " (" << p.observation_size() << " observations -> "
      << (discrete ? "argmax over " + std::to_string(p.output_size()) + " actions" : std::to_string(p.output_size()) + " clipped actions")
      << "), in float32. C++17, the standard library only; no heap, no exceptions.\n"
      << "#pragma once\n#include <cmath>\n#include <cstddef>\n#include <cstdint>\n#include <cstring>\n\nnamespace " << name << " {\n\n"
      << "inline constexpr const char* kEnvironment = \"" << p.environment << "\";\n"
      << "inline constexpr std::size_t kObservationSize = " << p.observation_size() << ";\n"
      << "inline constexpr bool kDiscrete = " << (discrete ? "true" : "false") << ";\n"
      << "/// Box: the action's size. Discrete: the number of actions (act() returns one index).\n"
      << "inline constexpr std::size_t kActionSize = " << p.output_size() << ";\n\n"
      << "namespace detail {\n\n"
      << "inline constexpr std::size_t kWidest = " << widest << ";\n";
  for (std::size_t l = 0; l < p.layers.size(); ++l) {
    // Stored transposed ([inputs][outputs]): the forward pass then runs over the outputs in its
    // inner loop, independent sums the compiler vectorises without reordering any of them.
    const auto& L = p.layers[l];
    std::vector<float> transposed(L.weight.size());
    for (std::int64_t o = 0; o < L.outputs; ++o)
      for (std::int64_t i = 0; i < L.inputs; ++i) transposed[i * L.outputs + o] = L.weight[o * L.inputs + i];
    array(out, "kWeightT" + std::to_string(l), transposed);
    array(out, "kBias" + std::to_string(l), L.bias);
  }
  if (!p.observation_shift.empty()) {
    array(out, "kObservationShift", p.observation_shift);
    array(out, "kObservationScale", p.observation_scale);
  }
  if (!discrete) {
    array(out, "kLow", p.low);
    array(out, "kHigh", p.high);
  }
  if (p.activation == Activation::tanh) out << kTanhFloat;
  if (p.activation == Activation::tanh)
    out << "\ntemplate <std::size_t N>\ninline void activate(float* y) { tanh_float<N>(y); }\n\n";
  else
    out << "\ntemplate <std::size_t N>\ninline void activate(float* y) {\n  for (std::size_t o = 0; o < N; ++o) {\n    const float x = y[o];\n    y[o] = [x] { "
        << activation_body(p.activation) << " }();\n  }\n}\n\n";
  out
      << "// y = W x + b (torch.nn.Linear; each output summed from its bias in the order of the inputs),\n"
      << "// then the activation unless this is the output layer.\n"
      << "template <std::size_t In, std::size_t Out, bool Activation>\n"
      << "inline void dense(const float* wt, const float* b, const float* x, float* y) {\n"
      << "  for (std::size_t o = 0; o < Out; ++o) y[o] = b[o];\n"
      << "  for (std::size_t i = 0; i < In; ++i) {\n"
      << "    const float xi = x[i];\n"
      << "    for (std::size_t o = 0; o < Out; ++o) y[o] += wt[i * Out + o] * xi;\n"
      << "  }\n"
      << "  if constexpr (Activation)\n"
      << "    activate<Out>(y);\n"
      << "}\n\n"
      << "/// The network's outputs (logits or means) for one observation.\n"
      << "inline void forward(const float* observation, float* output) {\n"
      << "  float a[kWidest], b[kWidest];\n";
  if (!p.observation_shift.empty())
    out << "  for (std::size_t i = 0; i < kObservationSize; ++i) a[i] = (observation[i] - kObservationShift[i]) * kObservationScale[i];\n";
  else
    out << "  for (std::size_t i = 0; i < kObservationSize; ++i) a[i] = observation[i];\n";
  for (std::size_t l = 0; l < p.layers.size(); ++l) {
    const bool last = l + 1 == p.layers.size();
    const char* from = l % 2 == 0 ? "a" : "b";
    const std::string to = last ? "output" : (l % 2 == 0 ? "b" : "a");
    out << "  dense<" << p.layers[l].inputs << ", " << p.layers[l].outputs << ", " << (last ? "false" : "true") << ">(kWeightT" << l
        << ", kBias" << l << ", " << from << ", " << to << ");\n";
  }
  out << "}\n\n}  // namespace detail\n\n";
  if (discrete) {
    out << "/// The action of the largest logit (the first of equal ones).\n"
        << "inline int act(const float* observation) {\n"
        << "  float logits[kActionSize];\n"
        << "  detail::forward(observation, logits);\n"
        << "  std::size_t best = 0;\n"
        << "  for (std::size_t k = 1; k < kActionSize; ++k)\n"
        << "    if (logits[k] > logits[best]) best = k;\n"
        << "  return static_cast<int>(best);\n}\n";
  } else {
    out << "/// The policy's mean action, clipped into the action box: writes action[0 .. kActionSize).\n"
        << "inline void act(const float* observation, float* action) {\n"
        << "  detail::forward(observation, action);\n"
        << "  for (std::size_t k = 0; k < kActionSize; ++k) {\n"
        << "    const float a = action[k] < detail::kHigh[k] ? action[k] : detail::kHigh[k];\n"
        << "    action[k] = a > detail::kLow[k] ? a : detail::kLow[k];\n"
        << "  }\n}\n";
  }
  out << "\n}  // namespace " << name << "\n";
  return out.str();
}

std::string policy_readme(const DensePolicy& p, const std::string& name, const std::string& source) {
  const bool discrete = p.output == DensePolicy::Output::argmax;
  std::ostringstream out;
  out << "# " << name << "\n\n"
      << "The deterministic policy of the run `" << source << "` on " << p.environment << ", exported by `athletes export`.\n"
      << "`" << name << ".hpp` is self-contained C++17: the weights are `constexpr` float arrays and the forward pass uses\n"
      << "the standard library only, with no heap allocation and no exceptions.\n\n"
      << "```cpp\n#include \"" << name << ".hpp\"\n\n"
      << "float observation[" << name << "::kObservationSize];  // as the environment observes, float32\n";
  if (discrete) out << "int action = " << name << "::act(observation);  // 0 .. " << p.output_size() - 1 << "\n";
  else out << "float action[" << name << "::kActionSize];\n" << name << "::act(observation, action);  // the mean, clipped to the action box\n";
  out << "```\n\n"
      << "Network: " << p.observation_size();
  for (const auto& L : p.layers) out << " -> " << L.outputs;
  out << ", " << config::name_of(p.activation) << " between layers"
      << (p.observation_shift.empty() ? "" : ", the observation normaliser folded in") << ".\n";
  return out.str();
}

}  // namespace athletes
