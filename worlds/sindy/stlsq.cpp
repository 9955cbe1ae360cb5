#include "worlds/sindy/stlsq.hpp"

#include <ATen/ATen.h>

namespace athletes {

namespace {

// The ridge solution on the terms in `support` ([F] bool) of one target; zero elsewhere.
at::Tensor ridge_on(const at::Tensor& gram, const at::Tensor& moment, const at::Tensor& support, double ridge) {
  at::Tensor xi = at::zeros_like(moment);
  const at::Tensor index = support.nonzero().squeeze(1);
  if (index.numel() == 0) return xi;
  const at::Tensor g = gram.index_select(0, index).index_select(1, index);
  const at::Tensor a = g + ridge * at::eye(index.numel(), g.options());
  // Least squares rather than a solve: with ridge 0 the library's dependent columns (sin² + cos²
  // = 1 beside the constant) make the system singular.
  xi.index_put_({index}, std::get<0>(at::linalg_lstsq(a, moment.index_select(0, index).unsqueeze(1), c10::nullopt, "gelsd")).squeeze(1));
  return xi;
}

}  // namespace

at::Tensor stlsq(const at::Tensor& gram_in, const at::Tensor& moments_in, const StlsqOptions& o) {
  const at::Tensor gram = gram_in.to(at::kDouble), moments = moments_in.to(at::kDouble);
  const std::int64_t F = gram.size(0), T = moments.size(1);
  at::Tensor xi = std::get<0>(at::linalg_lstsq(gram + o.ridge * at::eye(F, gram.options()), moments, c10::nullopt, "gelsd"));  // [F, T]
  for (std::int64_t t = 0; t < T; ++t) {
    at::Tensor support = at::ones({F}, gram.options().dtype(at::kBool));
    at::Tensor column = xi.select(1, t).clone();
    for (std::int64_t it = 0; it < o.max_iterations; ++it) {
      const at::Tensor kept = column.abs() >= o.threshold;
      const bool settled = kept.equal(support);
      support = kept;
      column = ridge_on(gram, moments.select(1, t), support, o.ridge);
      if (settled) break;
    }
    column.masked_fill_(column.abs() < o.threshold, 0.0);  // the last refit may leave small terms
    xi.select(1, t).copy_(column);
  }
  return xi;
}

}  // namespace athletes
