#include "worlds/common/transition_chains.hpp"

#include <ATen/ATen.h>

#include <string_view>
#include <unordered_map>

namespace athletes {

at::Tensor successor_rows(const Transitions& data) {
  const std::int64_t n = data.size();
  at::Tensor next = at::full({n}, -1, at::kLong);
  if (n == 0) return next;
  // Keys rounded to float32: a simulator that recomputes a step in another batch shape may differ
  // in the last bit of a double (random_transitions' x' against the next step's x, measured on
  // CartPole), while two states of one run that agree in all their float32 digits are one state.
  const at::Tensor x = data.x.to(at::kCPU, at::kFloat).contiguous();
  const at::Tensor x_next = data.x_next.to(at::kCPU, at::kFloat).contiguous();
  const at::Tensor continues = data.continues.to(at::kCPU, at::kDouble).contiguous();
  const std::int64_t width = x.size(1);
  const std::size_t bytes = static_cast<std::size_t>(width) * sizeof(float);
  const auto* xs = reinterpret_cast<const char*>(x.data_ptr<float>());
  const auto* xns = reinterpret_cast<const char*>(x_next.data_ptr<float>());
  const double* cont = continues.data_ptr<double>();
  std::int64_t* out = next.data_ptr<std::int64_t>();
  // Keyed by the state's bytes: walking backwards, the map holds each state's nearest later row.
  std::unordered_map<std::string_view, std::int64_t> later;
  later.reserve(static_cast<std::size_t>(n));
  for (std::int64_t r = n - 1; r >= 0; --r) {
    if (cont[r] >= 0.5) {
      const auto found = later.find(std::string_view(xns + r * bytes, bytes));
      if (found != later.end()) out[r] = found->second;
    }
    later.insert_or_assign(std::string_view(xs + r * bytes, bytes), r);
  }
  // Rows out of order (an ensemble member's bootstrap draws them at random): a successor recorded
  // earlier in the table, where there is no later one. `later` now holds each state's first row.
  for (std::int64_t r = 0; r < n; ++r) {
    if (out[r] >= 0 || cont[r] < 0.5) continue;
    const auto found = later.find(std::string_view(xns + r * bytes, bytes));
    if (found != later.end()) out[r] = found->second;
  }
  return next;
}

}  // namespace athletes
