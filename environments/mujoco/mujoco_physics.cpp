#include "environments/mujoco/mujoco_physics.hpp"

#include <mujoco/mujoco.h>
#include <torch/torch.h>

#include <stdexcept>

namespace athletes::mujoco {
namespace {

// x' = step(x, u) with the Jacobians of the forward pass as its backward.
struct MujocoStep : torch::autograd::Function<MujocoStep> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x, const at::Tensor& u,
                            const MujocoPhysics* physics) {
    auto lin = physics->step_rows(x, u, true);
    ctx->save_for_backward({lin.state_jacobian, lin.input_jacobian});
    ctx->saved_data["x_dtype"] = static_cast<std::int64_t>(x.scalar_type());
    ctx->saved_data["u_dtype"] = static_cast<std::int64_t>(u.scalar_type());
    return lin.next.to(x.options());
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor g = grad[0].to(at::kDouble).unsqueeze(1);  // [B, 1, 2N]
    const auto x_dtype = static_cast<at::ScalarType>(ctx->saved_data["x_dtype"].toInt());
    const auto u_dtype = static_cast<at::ScalarType>(ctx->saved_data["u_dtype"].toInt());
    return {at::bmm(g, saved[0]).squeeze(1).to(x_dtype), at::bmm(g, saved[1]).squeeze(1).to(u_dtype), at::Tensor()};
  }
};

}  // namespace

MujocoPhysics::MujocoPhysics(std::shared_ptr<const Task> task, std::shared_ptr<const Model> model,
                             const EnvironmentSpec& spec)
    : task_(std::move(task)), model_(std::move(model)), spec_(spec) {
  // The Physics sees Gymnasium's observation whatever layout the environment was built with.
  spec_.layout = ObservationLayout::gymnasium;
}

MujocoPhysics::~MujocoPhysics() = default;

Integrator MujocoPhysics::integrator() const {
  // MuJoCo's "Euler" updates the velocity first and the position with the new velocity.
  return model_->opt.integrator == mjINT_RK4 ? Integrator::rk4 : Integrator::semi_implicit_euler;
}

at::Tensor MujocoPhysics::physical_input(const at::Tensor& action) const {
  return athletes::physical_input(spec_, action);
}

DataPtr MujocoPhysics::acquire() const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!spare_.empty()) {
      DataPtr d = std::move(spare_.back());
      spare_.pop_back();
      return d;
    }
  }
  return make_data(*model_);
}

void MujocoPhysics::release(DataPtr d) const {
  std::lock_guard<std::mutex> lock(mutex_);
  spare_.push_back(std::move(d));
}

void MujocoPhysics::set_row(Data& d, const double* x, const double* u) const {
  // As a one-step golden case: mj_resetData, set_state (qpos, qvel, mj_forward), ctrl = u.
  mj_resetData(model_.get(), &d);
  std::copy_n(x, model_->nq, d.qpos);
  std::copy_n(x + model_->nq, model_->nv, d.qvel);
  mj_forward(model_.get(), &d);
  std::copy_n(u, model_->nu, d.ctrl);
}

MujocoPhysics::Linearised MujocoPhysics::step_rows(const at::Tensor& x_in, const at::Tensor& u_in, bool jacobians) const {
  const int nq = model_->nq, nv = model_->nv, nu = model_->nu, S = nq + nv;
  const at::Tensor x = x_in.detach().to(at::kCPU, at::kDouble).contiguous();
  const at::Tensor u = u_in.detach().to(at::kCPU, at::kDouble).contiguous();
  if (x.dim() != 2 || x.size(1) != S || u.dim() != 2 || u.size(1) != nu || u.size(0) != x.size(0))
    throw std::invalid_argument(spec_.id + " physics: expected x [B, " + std::to_string(S) + "] and u [B, " +
                                std::to_string(nu) + "], got " + c10::str(x.sizes()) + " and " + c10::str(u.sizes()));
  const std::int64_t B = x.size(0);
  Linearised out;
  out.next = at::empty({B, S}, at::kDouble);
  if (jacobians) {
    out.state_jacobian = at::empty({B, S, S}, at::kDouble);
    out.input_jacobian = at::empty({B, S, nu}, at::kDouble);
  }
  DataPtr d = acquire();
  const int frame_skip = task_->frame_skip();
  auto run = [&](const double* xr, const double* ur, double* next) {
    set_row(*d, xr, ur);
    for (int k = 0; k < frame_skip; ++k) mj_step(model_.get(), d.get());
    std::copy_n(d->qpos, nq, next);
    std::copy_n(d->qvel, nv, next + nq);
  };
  // MuJoCo 2.2.2's mjd_transitionFD linearises the Euler step whatever the integrator (measured:
  // exact against differences of mj_step under Euler, off by up to 8.6 under Hopper's RK4). So
  // Euler models chain its sub-step Jacobians, and other integrators take the same centered
  // differences (ε = 1e-6) of the whole frame_skip step.
  const bool euler = model_->opt.integrator == mjINT_EULER;
  std::vector<double> A(static_cast<std::size_t>(S * S)), Bk(static_cast<std::size_t>(S * nu));
  std::vector<double> J(A.size()), G(Bk.size()), tmpJ(A.size()), tmpG(Bk.size());
  std::vector<double> xp(S), up(nu), plus(S), minus(S);
  constexpr double eps = 1e-6;
  for (std::int64_t b = 0; b < B; ++b) {
    const double* xr = x.data_ptr<double>() + b * S;
    const double* ur = u.data_ptr<double>() + b * nu;
    double* next = out.next.data_ptr<double>() + b * S;
    if (!jacobians) {
      run(xr, ur, next);
      continue;
    }
    double* jx = out.state_jacobian.data_ptr<double>() + b * S * S;
    double* ju = out.input_jacobian.data_ptr<double>() + b * S * nu;
    if (!euler) {
      // Column j of ∂x'/∂x (and of ∂x'/∂u): (step(x + εe_j) − step(x − εe_j)) / 2ε.
      auto column = [&](double* jacobian, int width, int j, bool of_state) {
        std::copy_n(xr, S, xp.begin());
        std::copy_n(ur, nu, up.begin());
        double& v = of_state ? xp[j] : up[j];
        const double v0 = v;
        v = v0 + eps;
        run(xp.data(), up.data(), plus.data());
        v = v0 - eps;
        run(xp.data(), up.data(), minus.data());
        for (int i = 0; i < S; ++i) jacobian[i * width + j] = (plus[i] - minus[i]) / (2 * eps);
      };
      for (int j = 0; j < S; ++j) column(jx, S, j, true);
      for (int j = 0; j < nu; ++j) column(ju, nu, j, false);
      run(xr, ur, next);
      continue;
    }
    set_row(*d, xr, ur);
    std::fill(J.begin(), J.end(), 0.0);
    for (int i = 0; i < S; ++i) J[i * S + i] = 1;
    std::fill(G.begin(), G.end(), 0.0);
    for (int k = 0; k < frame_skip; ++k) {
      // One sub-step's linearisation at the current state: x_{k+1} ≈ A x_k + B u. For hinge and
      // slide joints the tangent space is qpos itself. Chained: J ← A J, G ← A G + B.
      mjd_transitionFD(model_.get(), d.get(), eps, 1, A.data(), Bk.data(), nullptr, nullptr);
      for (int i = 0; i < S; ++i) {
        for (int j = 0; j < S; ++j) {
          double sum = 0;
          for (int l = 0; l < S; ++l) sum += A[i * S + l] * J[l * S + j];
          tmpJ[i * S + j] = sum;
        }
        for (int j = 0; j < nu; ++j) {
          double sum = Bk[i * nu + j];
          for (int l = 0; l < S; ++l) sum += A[i * S + l] * G[l * nu + j];
          tmpG[i * nu + j] = sum;
        }
      }
      J.swap(tmpJ);
      G.swap(tmpG);
      mj_step(model_.get(), d.get());
    }
    std::copy_n(d->qpos, nq, next);
    std::copy_n(d->qvel, nv, next + nq);
    std::copy(J.begin(), J.end(), jx);
    std::copy(G.begin(), G.end(), ju);
  }
  release(std::move(d));
  return out;
}

at::Tensor MujocoPhysics::step(const at::Tensor& x, const at::Tensor& u) const {
  if (at::GradMode::is_enabled() && (x.requires_grad() || u.requires_grad()))
    return MujocoStep::apply(x, u, this);
  return step_rows(x, u, false).next.to(x.options());
}

at::Tensor MujocoPhysics::accelerations(const at::Tensor& x_in, const at::Tensor& u_in) const {
  const int nv = model_->nv, nu = model_->nu, S = model_->nq + nv;
  const at::Tensor x = x_in.detach().to(at::kCPU, at::kDouble).contiguous();
  const at::Tensor u = u_in.detach().to(at::kCPU, at::kDouble).contiguous();
  at::Tensor qacc = at::empty({x.size(0), nv}, at::kDouble);
  DataPtr d = acquire();
  for (std::int64_t b = 0; b < x.size(0); ++b) {
    set_row(*d, x.data_ptr<double>() + b * S, u.data_ptr<double>() + b * nu);
    mj_forward(model_.get(), d.get());
    std::copy_n(d->qacc, nv, qacc.data_ptr<double>() + b * nv);
  }
  release(std::move(d));
  return qacc.to(x_in.options());
}

at::Tensor MujocoPhysics::generalized_force(const at::Tensor& u) const {
  const int nu = model_->nu, nv = model_->nv;
  at::Tensor map = at::zeros({nv, nu}, at::kDouble);
  at::Tensor low = at::empty({nu}, at::kDouble), high = at::empty({nu}, at::kDouble);
  for (int a = 0; a < nu; ++a) {
    if (model_->actuator_trntype[a] != mjTRN_JOINT)
      throw std::runtime_error(spec_.id + ": actuator " + std::to_string(a) + " does not drive a joint");
    const int joint = model_->actuator_trnid[2 * a];
    map[model_->jnt_dofadr[joint]][a] = model_->actuator_gear[6 * a];
    const bool limited = model_->actuator_ctrllimited[a];
    low[a] = limited ? model_->actuator_ctrlrange[2 * a] : -HUGE_VAL;
    high[a] = limited ? model_->actuator_ctrlrange[2 * a + 1] : HUGE_VAL;
  }
  const auto opts = u.options();
  const at::Tensor clamped = at::min(at::max(u, low.to(opts)), high.to(opts));
  return at::matmul(clamped, map.to(opts).t());
}

at::Tensor MujocoPhysics::reward(const at::Tensor& x, const at::Tensor& u, const at::Tensor& x_next) const {
  return task_->reward(x, u, x_next, spec_.dt);
}

at::Tensor MujocoPhysics::terminated(const at::Tensor& x) const { return task_->terminated(x); }

at::Tensor MujocoPhysics::observe(const at::Tensor& x) const { return task_->observe(x); }

}  // namespace athletes::mujoco
