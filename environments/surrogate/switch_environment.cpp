#include "environments/surrogate/switch_environment.hpp"

#include <ATen/ATen.h>

#include "athletes/registry.hpp"
#include "athletes/world_model.hpp"

namespace athletes {
namespace {

std::shared_ptr<Environment> build_real(const SwitchEnvironment::Config& c, BuildContext& ctx) {
  if (c.real.empty()) throw std::invalid_argument("a switch environment needs `real:`");
  BuildContext rc = ctx.child("real");
  return c.real.build(rc);
}

std::shared_ptr<SurrogateEnvironment> build_surrogate(const SwitchEnvironment::Config& c, BuildContext& ctx,
                                                      const std::shared_ptr<Environment>& real) {
  BuildContext mc = ctx.child("world_model");
  mc.env = std::make_shared<EnvironmentSpec>(real->spec());
  mc.physics = physics_of(*real);
  std::shared_ptr<WorldModel> model = c.world_model.build(mc);
  SurrogateEnvironment::Options o;
  o.borrow = c.borrow;
  o.precision = c.precision;
  o.device = ctx.device;
  return std::make_shared<SurrogateEnvironment>(std::move(model), real, o);
}

}  // namespace

SwitchEnvironment::SwitchEnvironment(const Config& config, BuildContext& ctx)
    : SwitchEnvironment(build_real(config, ctx), nullptr) {
  surrogate_ = build_surrogate(config, ctx, real_);
  active_ = config.start_in_surrogate ? static_cast<Environment*>(surrogate_.get()) : real_.get();
}

SwitchEnvironment::SwitchEnvironment(std::shared_ptr<Environment> real, std::shared_ptr<SurrogateEnvironment> surrogate)
    : real_(std::move(real)), surrogate_(std::move(surrogate)), active_(real_.get()) {}

StepResult SwitchEnvironment::reset(std::optional<std::uint64_t> seed) {
  // The surrogate borrows its resets from the real environment, so both share one random stream.
  return active_->reset(seed);
}

StepResult SwitchEnvironment::switch_environment() {
  Environment* next = in_surrogate() ? real_.get() : static_cast<Environment*>(surrogate_.get());
  const at::Tensor x = physical(*active_).state();
  const EpisodeProgress p = physical(*active_).progress();
  StepResult r = physical(*next).set_state(x);
  physical(*next).set_progress(p);
  active_ = next;
  return r;
}

void SwitchEnvironment::save(TensorMap& out, const std::string& prefix) const {
  surrogate_->save(out, prefix + "surrogate.");  // includes the shared real environment
  out[prefix + "in_surrogate"] = at::scalar_tensor(in_surrogate() ? 1 : 0, at::kLong);
}

void SwitchEnvironment::load(const TensorMap& in, const std::string& prefix) {
  surrogate_->load(in, prefix + "surrogate.");
  active_ = require(in, prefix + "in_surrogate").item<std::int64_t>() ? static_cast<Environment*>(surrogate_.get()) : real_.get();
}

ATHLETES_REGISTER(Environment, SwitchEnvironment, "Switch");

}  // namespace athletes
