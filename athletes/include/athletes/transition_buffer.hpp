#pragma once
// Recorded transitions x --u--> x' in generalised coordinates: what world models are fitted to
// (Dyna's off-policy buffer D_off, trimmed to a capacity, oldest first out).
#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include "athletes/tensor_map.hpp"

namespace athletes {

struct Transitions {
  at::Tensor x;          // [n, 2N] generalised state before the step
  at::Tensor u;          // [n, U] physical input (force, torque)
  at::Tensor x_next;     // [n, 2N] the state the step reached (before any auto-reset)
  at::Tensor reward;     // [n]
  at::Tensor continues;  // [n] 1 unless the step terminated the episode

  std::int64_t size() const { return x.defined() ? x.size(0) : 0; }
  Transitions rows(const at::Tensor& index) const;
  Transitions to(const at::TensorOptions& options) const;  // floating tensors converted
};

class TransitionBuffer {
 public:
  /// capacity 0: unbounded.
  explicit TransitionBuffer(std::int64_t capacity = 0) : capacity_(capacity) {}

  /// Appends rows, dropping the oldest beyond the capacity. Rows with non-finite entries are
  /// refused (counted in rejected()): they would poison every model fitted to the buffer.
  void append(const Transitions& batch);
  std::int64_t size() const { return data_.size(); }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t rejected() const { return rejected_; }
  const Transitions& all() const { return data_; }
  /// `n` rows drawn uniformly with replacement.
  Transitions sample(std::int64_t n, at::Generator& generator) const;

  void save(TensorMap& out, const std::string& prefix) const;
  void load(const TensorMap& in, const std::string& prefix);

 private:
  std::int64_t capacity_;
  std::int64_t rejected_ = 0;
  Transitions data_;
};

}  // namespace athletes
