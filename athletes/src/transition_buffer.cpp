#include "athletes/transition_buffer.hpp"

#include <ATen/ATen.h>

#include <stdexcept>

namespace athletes {

Transitions Transitions::rows(const at::Tensor& index) const {
  auto i = index.to(x.device());
  return {x.index_select(0, i), u.index_select(0, i), x_next.index_select(0, i), reward.index_select(0, i),
          continues.index_select(0, i)};
}

Transitions Transitions::to(const at::TensorOptions& o) const {
  return {x.to(o), u.to(o), x_next.to(o), reward.to(o), continues.to(o)};
}

void TransitionBuffer::append(const Transitions& b) {
  if (b.size() == 0) return;
  const auto n = b.size();
  if (b.u.size(0) != n || b.x_next.size(0) != n || b.reward.size(0) != n || b.continues.size(0) != n)
    throw std::invalid_argument("transitions with a different number of rows per field");
  auto finite = b.x.isfinite().all(1).logical_and(b.x_next.isfinite().all(1)).logical_and(b.u.isfinite().all(1))
                    .logical_and(b.reward.isfinite());
  Transitions add = b;
  const auto kept = finite.sum().item<std::int64_t>();
  if (kept < n) {
    rejected_ += n - kept;
    add = b.rows(finite.nonzero().squeeze(1));
  }
  auto u = add.u.reshape({add.size(), -1});
  add.u = u;
  if (data_.size() == 0) {
    data_ = {add.x.clone(), u.clone(), add.x_next.clone(), add.reward.clone(), add.continues.clone()};
  } else {
    data_ = {at::cat({data_.x, add.x}), at::cat({data_.u, u}), at::cat({data_.x_next, add.x_next}),
             at::cat({data_.reward, add.reward}), at::cat({data_.continues, add.continues})};
  }
  if (capacity_ > 0 && data_.size() > capacity_) {
    const auto drop = data_.size() - capacity_;
    auto keep = [&](const at::Tensor& t) { return t.narrow(0, drop, capacity_).clone(); };
    data_ = {keep(data_.x), keep(data_.u), keep(data_.x_next), keep(data_.reward), keep(data_.continues)};
  }
}

Transitions TransitionBuffer::sample(std::int64_t n, at::Generator& generator) const {
  if (size() == 0) throw std::logic_error("sampling from an empty transition buffer");
  return data_.rows(at::randint(size(), {n}, generator, at::kLong));
}

void TransitionBuffer::save(TensorMap& out, const std::string& prefix) const {
  out[prefix + "rejected"] = at::scalar_tensor(rejected_, at::kLong);
  if (size() == 0) return;
  out[prefix + "x"] = data_.x.cpu();
  out[prefix + "u"] = data_.u.cpu();
  out[prefix + "x_next"] = data_.x_next.cpu();
  out[prefix + "reward"] = data_.reward.cpu();
  out[prefix + "continues"] = data_.continues.cpu();
}

void TransitionBuffer::load(const TensorMap& in, const std::string& prefix) {
  rejected_ = require(in, prefix + "rejected").item<std::int64_t>();
  if (in.find(prefix + "x") == in.end()) {
    data_ = {};
    return;
  }
  data_ = {require(in, prefix + "x").clone(), require(in, prefix + "u").clone(), require(in, prefix + "x_next").clone(),
           require(in, prefix + "reward").clone(), require(in, prefix + "continues").clone()};
}

}  // namespace athletes
