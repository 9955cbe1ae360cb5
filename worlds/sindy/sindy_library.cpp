#include "worlds/sindy/sindy_library.hpp"

#include <ATen/ATen.h>

#include <functional>
#include <stdexcept>

#include "athletes/numerics/jet.hpp"

namespace athletes {

SindyLibrary::SindyLibrary(const Coordinates& coordinates, std::int64_t inputs, std::int64_t degree, bool trigonometric)
    : coordinates_(coordinates), inputs_(inputs), degree_(degree), trigonometric_(trigonometric) {
  if (degree < 1) throw std::invalid_argument("a SINDy library needs degree >= 1");
  std::vector<std::string> variable;  // in the order variables() builds them
  for (std::size_t i = 0; i < coordinates.size(); ++i) {
    const std::string& q = coordinates.names[i];
    if (coordinates.is_angle[i] && trigonometric) {
      variable.push_back("sin(" + q + ")");
      variable.push_back("cos(" + q + ")");
    } else {
      variable.push_back(q);
    }
  }
  for (const auto& q : coordinates.names) variable.push_back(q + "_dot");
  for (std::int64_t k = 0; k < inputs; ++k) variable.push_back("u" + std::to_string(k));
  for (const auto& q : coordinates.names) state_names_.push_back(q);
  for (const auto& q : coordinates.names) state_names_.push_back(q + "_dot");

  names_.push_back("1");
  names_.insert(names_.end(), variable.begin(), variable.end());
  const auto V = static_cast<std::int64_t>(variable.size());
  for (std::int64_t d = 2; d <= degree; ++d) {
    // Non-decreasing index tuples (i1 <= i2 <= ... <= id): each monomial once.
    std::vector<std::int64_t> flat;
    std::vector<std::int64_t> index(static_cast<std::size_t>(d), 0);
    std::function<void(std::int64_t, std::int64_t)> enumerate = [&](std::int64_t position, std::int64_t from) {
      if (position == d) {
        flat.insert(flat.end(), index.begin(), index.end());
        std::string name;
        for (std::int64_t k = 0; k < d;) {
          std::int64_t power = 1;
          while (k + power < d && index[k + power] == index[k]) ++power;
          name += (name.empty() ? "" : " ") + variable[index[k]] + (power > 1 ? "^" + std::to_string(power) : "");
          k += power;
        }
        names_.push_back(name);
        return;
      }
      for (std::int64_t i = from; i < V; ++i) {
        index[position] = i;
        enumerate(position + 1, i);
      }
    };
    enumerate(0, 0);
    monomials_.push_back(at::tensor(flat, at::kLong).reshape({-1, d}));
  }
}

at::Tensor SindyLibrary::variables(const at::Tensor& x, const at::Tensor& u) const {
  const auto n = static_cast<std::int64_t>(coordinates_.size());
  std::vector<at::Tensor> parts;
  for (std::int64_t i = 0; i < n; ++i) {
    const at::Tensor q = x.select(1, i).unsqueeze(1);
    if (coordinates_.is_angle[i] && trigonometric_) {
      parts.push_back(at::sin(q));
      parts.push_back(at::cos(q));
    } else {
      parts.push_back(coordinates_.is_angle[i] ? ops::wrap_angle(q) : q);
    }
  }
  parts.push_back(x.slice(1, n, 2 * n));
  parts.push_back(u.to(x.scalar_type()).reshape({x.size(0), inputs_}));
  return at::cat(parts, 1);
}

at::Tensor SindyLibrary::operator()(const at::Tensor& x, const at::Tensor& u) const {
  const at::Tensor v = variables(x, u);
  std::vector<at::Tensor> columns{at::ones({x.size(0), 1}, x.options()), v};
  for (const at::Tensor& m : monomials_) {
    const at::Tensor index = m.to(x.device());
    at::Tensor product = v.index_select(1, index.select(1, 0));
    for (std::int64_t k = 1; k < index.size(1); ++k) product = product * v.index_select(1, index.select(1, k));
    columns.push_back(product);
  }
  return at::cat(columns, 1);
}

}  // namespace athletes
