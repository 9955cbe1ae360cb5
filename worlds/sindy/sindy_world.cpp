// Dyna-SINDy's world model (thesis §4.3.3, after SINDy-RL): a discrete-time map
// x' = x + Θ(x, u) Ξ, Θ a library of polynomials of (sin/cos of angles, other coordinates,
// velocities, inputs) and Ξ sparse. Ξ is fitted in closed form at every update on all the data:
// STLSQ on `ensemble` bootstrap resamples, the element-wise median of their coefficients kept
// (SINDy-RL's ensembling). The reward and continue heads are the learned world's (SGD).
#include <ATen/ATen.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "athletes/registry.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/sindy/sindy_library.hpp"
#include "worlds/sindy/stlsq.hpp"

namespace athletes {

class SindyWorld final : public LearnedWorld {
 public:
  struct Config {
    config::Bounded<std::int64_t, 1, 5> degree = 2;             // of the polynomials
    config::Bounded<double, 0.0, 1e6> threshold = 7e-3;          // STLSQ's λ
    config::Bounded<double, 0.0, 1e6> ridge = 5e-5;              // STLSQ's α
    config::Bounded<std::int64_t, 1, 10000> ensemble = 20;       // bootstrap fits; their median is used
    config::Bounded<std::int64_t, 1, 1000> max_iterations = 20;  // of STLSQ
    bool trigonometric = true;  // sin and cos of angle coordinates (false: the wrapped angle)
    WorldTraining training;  // the reward and continue heads only (the dynamics take no SGD)
  };

  SindyWorld(const Config& c, BuildContext& ctx) : LearnedWorld(c.training, ctx, false, 1), config_(c) {
    library_ = SindyLibrary(spec_.coordinates, u_dim_, c.degree, c.trigonometric);
    xi_ = net_->add("xi", at::zeros({library_.size(), 2 * n_}));
    xi_.set_requires_grad(false);  // fitted by regression; dreaming differentiates in x only
    finish_construction();
  }

  void save(TensorMap& out, const std::string& prefix) const override {
    LearnedWorld::save(out, prefix);
    out[prefix + "sindy.fitted_rows"] = at::tensor({fitted_rows_}, at::kLong);
  }
  void load(const TensorMap& in, const std::string& prefix) override {
    LearnedWorld::load(in, prefix);
    fitted_rows_ = in.at(prefix + "sindy.fitted_rows").item<std::int64_t>();
  }

  std::string equations() const override {
    std::ostringstream out;
    out << "SINDy world model of " << spec_.id << ": x' = x + Θ(x, u) Ξ, degree " << config_.degree.value
        << ", threshold " << config_.threshold.value << ", ridge " << config_.ridge.value << ", median of "
        << config_.ensemble.value << " bootstrap fits";
    if (fitted_rows_ > 0) out << " on " << fitted_rows_ << " transitions";
    else out << " (not fitted yet)";
    out << "\n";
    const at::Tensor xi = xi_.detach().to(at::kCPU, at::kDouble).contiguous();
    const auto& names = library_.names();
    std::size_t width = 0;
    for (const auto& s : library_.state_names()) width = std::max(width, s.size());
    for (std::int64_t t = 0; t < 2 * n_; ++t) {
      const std::string& lhs = library_.state_names()[t];
      out << "  " << lhs << "'" << std::string(width - lhs.size(), ' ') << " = " << lhs << std::string(width - lhs.size(), ' ');
      int terms = 0;
      for (std::int64_t f = 0; f < library_.size(); ++f) {
        const double c = xi[f][t].item<double>();
        if (c == 0) continue;
        char number[32];
        std::snprintf(number, sizeof number, "%.6g", std::abs(c));
        out << (c < 0 ? " - " : " + ") << number << (names[f] == "1" ? "" : " " + names[f]);
        ++terms;
      }
      if (terms == 0) out << "   (no term)";
      out << "\n";
    }
    return out.str();
  }

 private:
  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor*, const ForwardMode&) const override {
    return x + at::matmul(library_(x, u), xi_.to(x.scalar_type()));
  }

  std::optional<Metrics> fit_dynamics(const Transitions& all) override {
    torch::NoGradGuard no_grad;
    const Transitions d = all.to(options_.dtype(at::kDouble));
    const std::int64_t rows = d.size();
    const at::Tensor theta = library_(d.x, d.u.reshape({rows, u_dim_}));
    const at::Tensor target = state_difference(d.x_next, d.x);  // angles wrapped
    const StlsqOptions options{config_.threshold, config_.ridge, config_.max_iterations};
    std::vector<at::Tensor> members;
    for (std::int64_t k = 0; k < config_.ensemble; ++k) {
      // A bootstrap resample as row weights: how often each row was drawn.
      const at::Tensor drawn = at::randint(rows, {rows}, generator_, at::TensorOptions().dtype(at::kLong).device(theta.device()));
      const at::Tensor weights = at::bincount(drawn, {}, rows).to(at::kDouble).unsqueeze(1);
      const at::Tensor weighted = theta * weights;
      members.push_back(stlsq(at::matmul(weighted.t(), theta), at::matmul(weighted.t(), target), options));
    }
    // The ensemble's median (numpy's: the mean of the middle two for an even count).
    const at::Tensor xi = config_.ensemble == 1 ? members[0] : at::quantile(at::stack(members), 0.5, 0, false, "linear");
    xi_.copy_(xi.to(xi_.scalar_type()));
    fitted_rows_ = rows;
    const at::Tensor error = (state_difference(d.x + at::matmul(theta, xi), d.x_next) / delta_scale_.to(at::kDouble)).pow(2).mean();
    return Metrics{{"dynamics_loss", error.item<double>()},
                   {"terms", static_cast<double>((xi != 0).sum().item<std::int64_t>())},
                   {"non_finite_rows", 0.0}};
  }

  Config config_;
  SindyLibrary library_;
  at::Tensor xi_;  // [F, 2N]
  std::int64_t fitted_rows_ = 0;
};

ATHLETES_REGISTER(WorldModel, SindyWorld, "SINDy");

}  // namespace athletes
