#pragma once
// What the passes of the LNNc host kernels share (host_lagrangian_fit.hpp): the buffers, the
// forward's tape and the rows' adjoints. The passes themselves (host_lagrangian_passes.inc) are
// compiled once per instruction set (host_lagrangian_kernels.cpp). Included only there.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <memory>
#include <utility>
#include <vector>

#include <ATen/ATen.h>

#include "athletes/numerics/host_layer_kernels.hpp"
#include "worlds/lnn/host_lagrangian_fit.hpp"
#include "worlds/lnn/small_matrices.hpp"

namespace athletes::host_lagrangian {

using athletes::row_major_gemm;

// Buffers every pass writes in full before reading: resize() leaves them uninitialised (zero-
// filling the tape's buffers took ~10 % of a Hopper-size fit step, perf).
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  UninitialisedAllocator() = default;
  template <class U>
  UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T>
using Buffer = std::vector<T, UninitialisedAllocator<T>>;

// What the forward pass keeps for the reverse pass. Layer buffers are [B, H] or [B, K, H].
template <class T>
struct Tape {
  std::vector<Buffer<T>> h, d1, d2, d3, t, s, E, c;
  std::vector<Buffer<T>> delta;  // delta[l]: ∂L/∂(input of layer l); delta[layers] = head
  // Per row, in double: the regularised mass matrix A = M + εI [B, N, N], M [B, N, N], q̈ [B, N].
  std::vector<double> A, M, qdd;
  std::int64_t indefinite = 0;
};

// What row_backward writes for every row and reverse_layers reads: ∂L/∂z's adjoint [B, F] and,
// per layer, the tangents' t̄ [B, K, H] and the curvature weights' c̄ [B, H].
template <class T>
struct RowAdjoints {
  Buffer<T> dz_bar;
  std::vector<Buffer<T>> t_bar, c_bar;
  RowAdjoints(const HostLagrangianProblem& p, const std::vector<HostLagrangianLayer<T>>& hidden)
      : dz_bar(p.rows * p.features, T(0)), t_bar(hidden.size()), c_bar(hidden.size()) {
    for (std::size_t l = 0; l < hidden.size(); ++l) {
      t_bar[l].resize(p.rows * (p.coordinates + 1) * hidden[l].out);  // every row's written by row_backward
      c_bar[l].resize(p.rows * hidden[l].out);
    }
  }
};

}  // namespace athletes::host_lagrangian
