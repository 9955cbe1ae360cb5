// An ensemble of independently initialised world models of any type (PETS, MBPO; the thesis's
// "ensemble" made useful): each member is fitted on its own bootstrap of the data (rows drawn with
// replacement), an imagined step is taken by a member drawn at random for each row (trajectory
// sampling) or by the members' mean, and predict() reports the members' disagreement on the next
// state — the largest standard deviation over the state's entries — which the imagined episodes
// (SurrogateEnvironment's guards) and the dreaming update use to stop where the model is unsure.
// Rewards and continue probabilities are the members' mean.
#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "athletes/build_context.hpp"
#include "athletes/registry.hpp"
#include "athletes/spec.hpp"
#include "athletes/transition_buffer.hpp"
#include "athletes/world_model.hpp"

namespace athletes {

ATHLETES_ENUM(EnsembleStep, random_member, mean)

class Ensemble final : public WorldModel {
 public:
  struct Config {
    Spec<WorldModel> member = "LNNc";
    config::Bounded<std::int64_t, 2, 64> members = 5;
    bool bootstrap = true;  // false: every member fitted on all the data (they differ by initialisation)
    EnsembleStep step = EnsembleStep::random_member;
  };

  Ensemble(const Config& c, BuildContext& ctx)
      : config_(c),
        bootstrap_generator_(at::make_generator<at::CPUGeneratorImpl>(derive_seed(ctx.seed, "bootstrap"))),
        step_generator_(at::make_generator<at::CPUGeneratorImpl>(derive_seed(ctx.seed, "members"))) {
    for (std::int64_t i = 0; i < c.members; ++i) {
      BuildContext child = ctx.child("members." + std::to_string(i));  // its own seed
      members_.push_back(c.member.build(child));
    }
  }

  at::Tensor dynamics(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override {
    return predict(x, u, actor).next;
  }

  Prediction predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override {
    std::vector<at::Tensor> each;
    each.reserve(members_.size());
    for (const auto& m : members_) each.push_back(m->dynamics(x, u, actor));
    const at::Tensor all = at::stack(each);  // [K, B, D]
    Prediction p;
    {
      at::NoGradGuard no_grad;
      p.disagreement = all.detach().std(0, /*unbiased=*/false).amax(1);
    }
    if (config_.step == EnsembleStep::mean) {
      p.next = all.mean(0);
    } else {
      const std::int64_t K = all.size(0), B = all.size(1);
      const at::Tensor pick = at::randint(K, {B}, step_generator_, at::kLong).to(all.device());
      // Row b from member pick[b]: the gradient reaches only the member that took the step.
      p.next = all.permute({1, 0, 2}).gather(1, pick.view({B, 1, 1}).expand({B, 1, all.size(2)})).squeeze(1);
    }
    return p;
  }

  // The members' smallest: the ensemble's physics breaks where any member's does.
  at::Tensor physical_margin(const at::Tensor& x, const at::Tensor& u, const Actor* actor) const override {
    at::Tensor lowest;
    for (const auto& m : members_) {
      const at::Tensor margin = m->physical_margin(x, u, actor);
      if (margin.defined()) lowest = lowest.defined() ? at::minimum(lowest, margin) : margin;
    }
    return lowest;
  }

  at::Tensor reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const override {
    at::Tensor sum;
    for (const auto& m : members_) sum = sum.defined() ? sum + m->reward(x, u, x_next) : m->reward(x, u, x_next);
    return sum / static_cast<double>(members_.size());
  }

  at::Tensor continues(const at::Tensor& x_next) const override {
    at::Tensor sum;
    for (const auto& m : members_) sum = sum.defined() ? sum + m->continues(x_next) : m->continues(x_next);
    return sum / static_cast<double>(members_.size());
  }

  // Each member on its bootstrap of the data; the metrics are the members' mean (the fit losses'
  // spread is the largest member's minus the smallest's).
  Metrics update(const TransitionBuffer& data, const Actor* actor) override {
    Metrics mean;
    double worst = -INFINITY, best = INFINITY;
    for (const auto& m : members_) {
      Metrics fitted;
      if (config_.bootstrap && data.size() > 0) {
        TransitionBuffer resampled;
        resampled.append(data.sample(data.size(), bootstrap_generator_));
        fitted = m->update(resampled, actor);
      } else {
        fitted = m->update(data, actor);
      }
      for (const auto& [k, v] : fitted) mean[k] += v / static_cast<double>(members_.size());
      if (auto it = fitted.find("dynamics_loss"); it != fitted.end()) worst = std::max(worst, it->second), best = std::min(best, it->second);
    }
    if (std::isfinite(worst)) mean["dynamics_loss_spread"] = worst - best;
    return mean;
  }

  void save(TensorMap& out, const std::string& prefix) const override {
    for (std::size_t i = 0; i < members_.size(); ++i) members_[i]->save(out, prefix + "members." + std::to_string(i) + ".");
    out[prefix + "bootstrap_generator"] = bootstrap_generator_.get_state();
    out[prefix + "step_generator"] = step_generator_.get_state();
  }

  void load(const TensorMap& in, const std::string& prefix) override {
    for (std::size_t i = 0; i < members_.size(); ++i) members_[i]->load(in, prefix + "members." + std::to_string(i) + ".");
    bootstrap_generator_.set_state(require(in, prefix + "bootstrap_generator"));
    step_generator_.set_state(require(in, prefix + "step_generator"));
  }

  bool takes_actor_jet() const override { return members_.front()->takes_actor_jet(); }

 private:
  Config config_;
  std::vector<std::shared_ptr<WorldModel>> members_;
  at::Generator bootstrap_generator_;
  mutable at::Generator step_generator_;  // dynamics() is const: drawing a member is not a change of the model
};

ATHLETES_REGISTER(WorldModel, Ensemble, "Ensemble");

}  // namespace athletes
