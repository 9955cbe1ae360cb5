#include "algorithms/batch_size.hpp"

#include <limits>

#include "athletes/config/codec.hpp"

namespace athletes {

BatchSize BatchSize::from_node(const config::Node& n, const std::string& path) {
  if (n.is_scalar() && n.text() == "all") return {0};
  std::int64_t v = config::decode_int(n, path, 1, std::numeric_limits<std::int64_t>::max(), "int64");
  return {v};
}

config::Node BatchSize::to_node() const { return config::Node::scalar(value == 0 ? "all" : std::to_string(value)); }

}  // namespace athletes
