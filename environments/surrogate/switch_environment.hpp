#pragma once
// Holds a real and a surrogate environment and swaps between them mid-run (§B.3.1), continuing
// from the current state and step count in both directions.
#include <memory>

#include "athletes/build_context.hpp"
#include "athletes/environment.hpp"
#include "athletes/spec.hpp"
#include "environments/surrogate/surrogate_environment.hpp"

namespace athletes {

class SwitchEnvironment final : public Environment,
                                public PhysicalEnvironment,
                                public PolicyConditionedEnvironment,
                                public RenderableEnvironment {
 public:
  struct Config {
    Spec<Environment> real;
    Spec<WorldModel> world_model = "GroundTruth";
    Borrowing borrow;
    bool start_in_surrogate = false;
    Precision precision = Precision::float64;
  };

  SwitchEnvironment(const Config& config, BuildContext& ctx);
  SwitchEnvironment(std::shared_ptr<Environment> real, std::shared_ptr<SurrogateEnvironment> surrogate);

  bool in_surrogate() const { return active_ == surrogate_.get(); }
  /// Swaps to the other environment, which continues from the current state and step counts.
  StepResult switch_environment();
  Environment& real() { return *real_; }
  SurrogateEnvironment& surrogate() { return *surrogate_; }

  const EnvironmentSpec& spec() const override { return real_->spec(); }
  StepResult reset(std::optional<std::uint64_t> seed) override;
  StepResult reset_where(const at::Tensor& mask) override { return active_->reset_where(mask); }
  StepResult step(const at::Tensor& action) override { return active_->step(action); }
  at::Tensor state() const override { return physical(*active_).state(); }
  StepResult set_state(const at::Tensor& state) override { return physical(*active_).set_state(state); }
  EpisodeProgress progress() const override { return physical(*active_).progress(); }
  void set_progress(const EpisodeProgress& p) override { physical(*active_).set_progress(p); }
  std::shared_ptr<const Physics> physics() const override { return physics_of(*real_); }
  void set_acting_policy(const Actor* actor) override { surrogate_->set_acting_policy(actor); }
  // Both sides are drawn as the real system.
  RenderInfo render_info() const override { return athletes::renderable(*real_).render_info(); }
  std::unique_ptr<StateRenderer> make_renderer(RenderSize size) const override {
    return athletes::renderable(*real_).make_renderer(size);
  }
  void save(TensorMap& out, const std::string& prefix) const override;
  void load(const TensorMap& in, const std::string& prefix) override;

 private:
  std::shared_ptr<Environment> real_;
  std::shared_ptr<SurrogateEnvironment> surrogate_;
  Environment* active_;
};

}  // namespace athletes
