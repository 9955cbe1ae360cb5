#include "athletes/build_context.hpp"

namespace athletes {

std::uint64_t derive_seed(std::uint64_t seed, std::string_view label) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a of the label
  for (unsigned char c : label) h = (h ^ c) * 1099511628211ULL;
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (h | 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::string BuildContext::child_path(std::string_view name) const {
  return path.empty() ? std::string(name) : path + "." + std::string(name);
}

BuildContext BuildContext::child(std::string_view name) const {
  BuildContext c = *this;
  c.path = child_path(name);
  c.seed = derive_seed(seed, name);
  return c;
}

}  // namespace athletes
