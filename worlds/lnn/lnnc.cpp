// LNNc, the Lagrangian neural network for control (thesis §3.1.3, Fig. 3.3). A network of the
// block architecture maps (features of x = (q, q̇), optionally the action) to K Lagrangians whose
// sum is L; q̈ follows from the Euler–Lagrange equation with M solved (euler_lagrange.hpp) and
// the state is stepped by the environment's integration scheme.
//   partial      the action is an input of L like any other;
//   full         L̃(q, q̇) = L(q, q̇, π(q, q̇)): the actor inside L, every derivative total;
//                the action's value is the recorded one, its derivatives the actor's
//                (`world_action: taken`), or the actor's own action (`actor`, Alg. 6 literally);
//   generalized  plus a network for a non-conservative generalised force (Xiao et al., Eq. 11).
// Actions may also enter as an input-affine generalised force F = B·u (`action_input: force`
// or `both`): a periodic-feature L cannot represent a torque term u·q, B·u can.
#include <ATen/ATen.h>
#include <torch/torch.h>

#include <optional>

#include "athletes/derivatives.hpp"
#include "athletes/registry.hpp"
#include "athletes/transition_buffer.hpp"
#include "worlds/common/integrate.hpp"
#include "worlds/common/learned_world.hpp"
#include "worlds/lnn/euler_lagrange.hpp"
#include "worlds/lnn/mlp_lagrangian.hpp"

namespace athletes {

ATHLETES_ENUM(LagrangianMode, partial, full)
ATHLETES_ENUM(ActionInput, lagrangian, force, both)
ATHLETES_ENUM(DerivativePath, closed_form, autograd)
ATHLETES_ENUM(WorldAction, taken, actor)
ATHLETES_ENUM(LagrangianArchitecture, blocks, mlp)

class LNNc final : public LearnedWorld {
 public:
  struct Config {
    LagrangianMode mode = LagrangianMode::partial;
    bool generalized = false;
    ActionInput action_input = ActionInput::both;
    LagrangianArchitecture architecture = LagrangianArchitecture::blocks;
    std::vector<std::int64_t> hidden{64, 64};
    WorldActivation activation = WorldActivation::softplus;  // of the `mlp` architecture
    config::Bounded<std::int64_t, 1, 100000> num_lagrangians = 1000;
    config::Bounded<std::int64_t, 1, 64> ensemble = 1;  // members whose Lagrangians are averaged
    config::Bounded<std::int64_t, 1, 2> polynomial_degree = 2;
    bool raw_angles = true;  // the wrapped angle as a feature beside sin and cos
    config::Bounded<std::int64_t, 1, 1024> se_ratio = 4;
    config::Bounded<double, 0.0, 0.9> dropout = 0.0;
    config::Bounded<double, 0.0, 1e6> mass_regularizer = 1e-3;      // εI added to M
    config::Bounded<double, 0.0, 1e6> velocity_regularizer = 0.0;   // c|q̇|² added to L
    config::Bounded<double, 0.0, 1e6> mass_penalty = 0.0;  // weight of mean relu(−λ_min(M))² in the loss
    std::optional<Integrator> integrator;  // default: the simulator's scheme
    DerivativePath derivatives = DerivativePath::closed_form;
    WorldAction world_action = WorldAction::taken;
    WorldTraining training;
  };

  LNNc(const Config& c, BuildContext& ctx)
      : LearnedWorld(c.training, ctx, c.raw_angles, c.polynomial_degree), config_(c) {
    integrator_ = c.integrator ? *c.integrator : (physics_ ? physics_->integrator() : Integrator::euler);
    if (dt_ <= 0) throw std::invalid_argument(spec_.id + ": LNNc needs the environment's time step");
    const bool action_in_l = c.action_input != ActionInput::force;
    const std::int64_t in = encoding_.size() + (action_in_l ? u_dim_ : 0);
    for (std::int64_t m = 0; m < c.ensemble; ++m) {
      const std::string name = "member" + std::to_string(m);
      if (c.architecture == LagrangianArchitecture::blocks)
        block_members_.emplace_back(*net_, name, in, c.hidden, c.num_lagrangians, c.se_ratio, c.dropout, generator_);
      else
        mlp_members_.emplace_back(*net_, name, in, c.hidden, c.num_lagrangians, c.activation, generator_);
    }
    if (c.action_input != ActionInput::lagrangian)
      input_matrix_ = net_->register_parameter("force_input_matrix", (at::rand({n_, u_dim_}, generator_) * 2 - 1) * 0.1);
    if (c.generalized)
      force_net_ = Mlp(*net_, "generalized_force", encoding_.size() + u_dim_, c.hidden, n_, WorldActivation::softplus, generator_);
    finish_construction();
  }

 private:
  // One member's K Lagrangians summed. Summing K linear heads is one head with summed weights,
  // so the sum is collapsed before the output layer (the gradient still reaches every head).
  template <class V>
  V member_lagrangian(std::size_t m, const V& in, const ForwardMode& mode) const {
    const Dense& out = config_.architecture == LagrangianArchitecture::blocks ? block_members_[m].output : mlp_members_[m].layers.back();
    const Dense summed{out.W.sum(0, true), out.b.sum(0, true)};
    if (config_.architecture == LagrangianArchitecture::blocks) {
      V h = in;
      for (const auto& b : block_members_[m].blocks) h = b(h, mode);
      return summed(h);
    }
    const Mlp& net = mlp_members_[m];
    V h = in;
    for (std::size_t i = 0; i + 1 < net.layers.size(); ++i) h = activate(net.layers[i](h), net.activation);
    return summed(h);
  }

  // L(x, u) [B, 1] on tensors or jets; `action` is the action's representation in the same type.
  template <class V>
  V lagrangian_input(const V& x, const V* action) const {
    V in = features_(encoding_.features(x));
    if (action) in = ops::cat({in, ops::affine(*action, 1.0 / u_scale_, at::Tensor())});
    return in;
  }

  // The plain-MLP Lagrangian's Euler–Lagrange terms in closed form, contracted with the output
  // first and taken in the N + 1 directions the equation needs (mlp_lagrangian.hpp): much
  // cheaper than pushing dense jets through every layer.
  LagrangianTerms mlp_lagrangian_terms(const Jet& X, const Jet* action) const {
    const Jet in = lagrangian_input(X, action);
    // With one coordinate N + 1 = 2N: the plain closed form then saves building the directions.
    const bool directional = n_ > 1;
    const at::Tensor directions = directional ? euler_lagrange_directions(X.value) : at::Tensor();
    Derivatives sum;
    for (const auto& net : mlp_members_) {
      const Dense& out = net.layers.back();
      const Dense head{out.W.sum(0, true), out.b.sum(0, true)};
      Derivatives d = directional ? mlp_scalar_directional(net, head, in, directions) : mlp_scalar_derivatives(net, head, in);
      sum.gradient = sum.gradient.defined() ? sum.gradient + d.gradient : d.gradient;
      sum.hessian = sum.hessian.defined() ? sum.hessian + d.hessian : d.hessian;
    }
    const double members = static_cast<double>(mlp_members_.size());
    if (members > 1) {
      sum.gradient = sum.gradient / members;
      sum.hessian = sum.hessian / members;
    }
    LagrangianTerms terms = directional ? lagrangian_terms_directional(sum, n_) : lagrangian_terms(sum, n_);
    if (config_.velocity_regularizer > 0)  // c|q̇|²: 2c on M's diagonal
      terms.mass = terms.mass + 2 * config_.velocity_regularizer.value * at::eye(n_, terms.mass.options());
    return terms;
  }

  template <class V>
  V lagrangian(const V& x, const V* action, const ForwardMode& mode) const {
    V in = lagrangian_input(x, action);
    const std::size_t members = static_cast<std::size_t>(config_.ensemble.value);
    V L = member_lagrangian(0, in, mode);
    for (std::size_t m = 1; m < members; ++m) L = ops::add(L, member_lagrangian(m, in, mode));
    if (members > 1) L = ops::scale(L, 1.0 / static_cast<double>(members));
    if (config_.velocity_regularizer > 0) {
      std::vector<std::int64_t> v;
      for (std::int64_t i = 0; i < n_; ++i) v.push_back(n_ + i);
      L = ops::add(L, ops::scale(ops::sum_features(ops::square(ops::columns(x, v))), config_.velocity_regularizer.value));
    }
    return L;
  }

  at::Tensor forces(const at::Tensor& x, const at::Tensor& u) const {
    at::Tensor F;
    if (input_matrix_.defined()) F = at::mm(u / u_scale_, input_matrix_.t());
    if (config_.generalized) {
      auto f = force_net_(at::cat({features_(encoding_.features(x)), u / u_scale_}, 1));
      F = F.defined() ? F + f : f;
    }
    return F;
  }

  // M, C and ∇_q L of the Euler–Lagrange equation at the states x.
  LagrangianTerms euler_lagrange_terms(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
    const bool action_in_l = config_.action_input != ActionInput::force;
    const bool full = config_.mode == LagrangianMode::full && actor && action_in_l;
    LagrangianTerms terms;
    if (config_.derivatives == DerivativePath::closed_form) {
      const Jet X = Jet::variable(x);
      Jet A;
      if (full) {
        A = actor->physical_input_jet(X);
        if (config_.world_action == WorldAction::taken) A = A.with_value(u);
      } else if (action_in_l) {
        A = Jet::constant(u, 2 * n_);
      }
      const bool dropout = mode.training && config_.dropout > 0;
      if (config_.architecture == LagrangianArchitecture::mlp && !dropout)
        terms = mlp_lagrangian_terms(X, action_in_l ? &A : nullptr);
      else
        terms = lagrangian_terms(lagrangian(X, action_in_l ? &A : nullptr, mode), n_);
    } else {
      auto L = [&](const at::Tensor& xs) {
        at::Tensor a = u;
        if (full) {
          const at::Tensor pi = actor->physical_input(xs);
          a = config_.world_action == WorldAction::taken ? u + pi - pi.detach() : pi;
        }
        return lagrangian(xs, action_in_l ? &a : nullptr, mode).squeeze(1);
      };
      terms = lagrangian_terms(hessian_autograd(L, x, /*create_graph=*/true), n_);
    }
    return terms;
  }

  at::Tensor accelerations(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const {
    const at::Tensor qdot = x.narrow(1, n_, n_);
    const LagrangianTerms terms = euler_lagrange_terms(x, u, actor, mode);
    if (mode.training) {
      record_mass_statistics(terms.mass);
      if (config_.mass_penalty > 0) {
        // A physical mass matrix is positive definite: penalise negative eigenvalues.
        const at::Tensor M = 0.5 * (terms.mass + terms.mass.transpose(1, 2));
        const at::Tensor lowest = n_ == 1 ? M.select(2, 0).select(1, 0) : std::get<0>(at::linalg_eigh(M)).select(1, 0);
        const at::Tensor p = at::relu(-lowest).pow(2).nan_to_num(0.0, 0.0, 0.0).mean();
        mass_penalty_ = mass_penalty_.defined() ? mass_penalty_ + p : p;
      }
    }
    return euler_lagrange_accelerations(terms, qdot, forces(x, u), config_.mass_regularizer);
  }

  at::Tensor predict(const at::Tensor& x, const at::Tensor& u, const Actor* actor, const ForwardMode& mode) const override {
    return integrate(x, dt_, integrator_, [&](const at::Tensor& s) { return accelerations(s, u, actor, mode); });
  }

  void fit_normalization(const Transitions& all) override {
    LearnedWorld::fit_normalization(all);
    orient_kinetic_energy(all);
  }

  // L and −L (with −F) describe the same motion, but M + εI is well conditioned only where M is
  // positive definite. A random Lagrangian may start with M negative on most states (measured:
  // one seed in three on Pendulum); fitted from there, M changed sign across the state space,
  // its singular states gave q̈ outliers and the model ended worse than constant velocity. So
  // the initial sign is chosen under which M is positive definite on most of the first data.
  void orient_kinetic_energy(const Transitions& all) {
    torch::NoGradGuard no_grad;
    const std::int64_t rows = std::min<std::int64_t>(all.size(), 1024);
    const LagrangianTerms t = euler_lagrange_terms(all.x.narrow(0, 0, rows), all.u.narrow(0, 0, rows).reshape({rows, u_dim_}), nullptr, ForwardMode{});
    const at::Tensor M = 0.5 * (t.mass + t.mass.transpose(1, 2));
    const double positive = (std::get<1>(at::linalg_cholesky_ex(M)) == 0).to(at::kDouble).mean().item<double>();
    if (positive >= 0.5) return;
    for (auto& m : mlp_members_) negate(m.layers.back());
    for (auto& m : block_members_) negate(m.output);
    if (input_matrix_.defined()) input_matrix_.neg_();
    if (config_.generalized) negate(force_net_.layers.back());
  }

  static void negate(const Dense& d) {
    d.W.neg_();
    d.b.neg_();
  }

  void record_mass_statistics(const at::Tensor& M) const {
    torch::NoGradGuard no_grad;
    const auto Md = M.detach() + config_.mass_regularizer.value * at::eye(n_, M.options());
    const auto info = std::get<1>(at::linalg_cholesky_ex(Md));
    not_pd_ += (info != 0).sum().item<double>();
    mass_samples_ += static_cast<double>(M.size(0));
  }

  at::Tensor extra_loss(const Transitions&, Metrics& metrics) const override {
    if (mass_samples_ > 0) metrics["mass_not_pd_fraction"] = not_pd_ / mass_samples_;
    not_pd_ = mass_samples_ = 0;
    at::Tensor penalty = mass_penalty_;
    mass_penalty_ = at::Tensor();
    if (!penalty.defined()) return {};
    metrics["mass_penalty"] = penalty.item<double>();
    return config_.mass_penalty.value * penalty;
  }

  Config config_;
  Integrator integrator_;
  std::vector<BlockStack> block_members_;
  std::vector<Mlp> mlp_members_;
  at::Tensor input_matrix_;  // B in F = B·u
  Mlp force_net_;
  mutable double not_pd_ = 0, mass_samples_ = 0;
  mutable at::Tensor mass_penalty_;  // of the current SGD step's predictions
};

ATHLETES_REGISTER(WorldModel, LNNc, "LNNc");

}  // namespace athletes
