#include "athletes/space.hpp"

#include <c10/core/ScalarType.h>

namespace athletes {

Space Space::box(std::vector<double> low, std::vector<double> high, c10::ScalarType dtype) {
  Space s;
  s.kind = Kind::Box;
  s.shape = {static_cast<std::int64_t>(low.size())};
  s.low = std::move(low);
  s.high = std::move(high);
  s.dtype = dtype;
  return s;
}

Space Space::discrete(std::int64_t n) {
  Space s;
  s.kind = Kind::Discrete;
  s.n = n;
  s.dtype = c10::ScalarType::Long;
  return s;
}

std::int64_t Space::flat_size() const {
  if (is_discrete()) return 1;
  std::int64_t n_ = 1;
  for (auto d : shape) n_ *= d;
  return n_;
}

std::string Space::str() const {
  if (is_discrete()) return "Discrete(" + std::to_string(n) + ")";
  std::string s = "Box(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "x" : "") + std::to_string(shape[i]);
  return s + ", " + c10::toString(dtype) + ")";
}

}  // namespace athletes
