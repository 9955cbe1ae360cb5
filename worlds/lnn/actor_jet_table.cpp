#include "worlds/lnn/actor_jet_table.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <vector>

namespace athletes {

Jet actor_jet(const Actor& actor, const at::Tensor& x) {
  torch::NoGradGuard no_grad;
  const Jet a = actor.physical_input_jet(Jet::variable(x));
  return {a.value.detach(), a.jacobian.detach(), a.hessian.defined() ? a.hessian.detach() : at::Tensor()};
}

at::Tensor actor_jet_table(const Actor& actor, const at::Tensor& x, std::int64_t chunk) {
  std::vector<at::Tensor> chunks;
  for (std::int64_t start = 0; start < x.size(0); start += chunk) {
    const Jet a = actor_jet(actor, x.narrow(0, start, std::min(chunk, x.size(0) - start)).contiguous());
    const std::int64_t B = a.value.size(0);
    std::vector<at::Tensor> parts{a.value.reshape({B, -1}), a.jacobian.reshape({B, -1})};
    if (a.hessian.defined()) parts.push_back(a.hessian.reshape({B, -1}));
    chunks.push_back(at::cat(parts, 1));
  }
  return at::cat(chunks, 0);
}

Jet unpack_actor_jet(const at::Tensor& rows, std::int64_t actions, std::int64_t coordinates) {
  const std::int64_t B = rows.size(0), U = actions, D = 2 * coordinates;
  Jet a{rows.narrow(1, 0, U), rows.narrow(1, U, U * D).reshape({B, U, D}), at::Tensor()};
  if (rows.size(1) > U + U * D) a.hessian = rows.narrow(1, U + U * D, U * D * D).reshape({B, U, D, D});
  return a;
}

}  // namespace athletes
