#pragma once
// One SGD step's loss and gradient of LNNc's fit (a plain-MLP Lagrangian, one-stage integrator)
// on host memory, without an autograd graph: the closed-form Euler–Lagrange terms in the N + 1
// directions the equation needs, the small solve for q̈, the integrator, the (Huber) loss on the
// normalised error, the mass penalty, and the reverse pass of all of it to the MLP's parameters
// through BLAS products and plain loops. What does not depend on the parameters (the features'
// and the actor's jets) is the caller's. The autograd path (lnnc.cpp) is the reference it is
// tested against (tests/worlds/host_lagrangian_fit_test.cpp).
//
// Per row, with layers a_l = W_l h_{l-1} + b_l, h_l = σ(a_l), directions' tangents
// t_l = W_l (σ'(a_{l-1}) ⊙ t_{l-1}) (t_0 = ∂z/∂x V), adjoints δ_L = w (the summed heads),
// δ_{l-1} = W_lᵀ (δ_l ⊙ σ'(a_l)) and c_l = δ_l ⊙ σ''(a_l):
//   Vᵀ∇²L V = Σ_l t_lᵀ diag(c_l) t_l + Σ_f (∂L/∂z_f) Vᵀ∇²z_f V,   ∇_q L = (∂z/∂q)ᵀ δ_0,
// and M = (Vᵀ∇²L V)[:N, :N], C q̇ = (Vᵀ∇²L V)[:N, N]. The reverse pass brings σ''' in through c_l.
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "athletes/numerics/activation.hpp"
#include "athletes/physics.hpp"

namespace athletes {

/// The instruction sets the kernels are compiled for (host_lagrangian_kernels.cpp): the build's
/// target (plain x86-64 for Debian's packages), and AVX-512 (x86-64-v4) where the CPU has it.
/// Both compute the same numbers, bit for bit: no contraction into FMAs, no reassociated sums.
enum class HostLagrangianIsa { baseline, avx512 };
bool host_lagrangian_isa_supported(HostLagrangianIsa isa);
/// The best this CPU supports, unless ATHLETES_LNN_KERNELS names one (`baseline`, `avx512`).
HostLagrangianIsa host_lagrangian_isa();

struct HostLagrangianProblem {
  std::int64_t rows = 0, features = 0, coordinates = 0;  // B, F, N
  Activation activation = Activation::softplus;          // softplus or tanh (supported())
  Integrator integrator = Integrator::semi_implicit_euler;  // euler or semi_implicit_euler
  double dt = 0, mass_regularizer = 0, velocity_regularizer = 0, mass_penalty = 0;
  std::optional<double> huber_delta;
  HostLagrangianIsa isa = host_lagrangian_isa();
  /// Rows a block (0: as many as keep a block's buffers within a few MB, so that the passes
  /// between its products work from cache and memory stays bounded) in the fit, the model's step
  /// and its reverse pass, and a stage kept for no backward and its reverse pass. The same numbers
  /// to rounding (the gradients summed block by block); one block where the batch fits.
  std::int64_t block_rows = 0;

  static bool supported(Activation a) { return a == Activation::softplus || a == Activation::tanh; }
  static bool supported(Activation a, Integrator i) {
    return supported(a) && (i == Integrator::euler || i == Integrator::semi_implicit_euler);
  }
};

/// A hidden layer y = W x + b (W [out, in] row-major) and where its gradient goes.
template <class T>
struct HostLagrangianLayer {
  const T* W;
  const T* b;
  std::int64_t out, in;
  T* grad_W;  // accumulated into
  T* grad_b;
};

/// What the parameters do not change, row-major. K = N + 1 directions.
template <class T>
struct HostLagrangianInputs {
  const T* z;            // [B, F] the network's input
  const T* tangents;     // [B, K, F] ∂z/∂x V
  const T* curvatures;   // [B, F, K, K] Vᵀ ∇²z_f V, or nullptr where z is affine in x
  const T* jacobian_q;   // [B, F, N] ∂z/∂q
  const T* x;            // [B, 2N]
  const T* x_next;       // [B, 2N] the targets
  const T* delta_scale;  // [2N] the error's normalisation
  const bool* is_angle;  // [2N] wrapped differences
  // [B, N] a generalised force added to the equation's right side, M q̈ = ∇_q L − C q̇ + Q (the
  // input force B·u and the non-conservative force network of LNNc's generalised mode), or
  // nullptr. Integrator stages only (host_lagrangian_accelerations): the fused fit and step
  // refuse it.
  const T* force = nullptr;
};

struct HostLagrangianResult {
  bool finite = true;        // false: a non-finite number appeared; nothing was accumulated
  double loss = 0;           // the state loss plus the weighted penalty
  double penalty = 0;        // mean relu(−λ_min(M))² (0 without a mass penalty)
  std::int64_t indefinite = 0;  // rows whose M + εI is not positive definite
};

/// Loss and gradients (added to the layers' grad_W/grad_b and to grad_head [H_last], the summed
/// output weights' gradient) for one batch.
template <class T>
HostLagrangianResult host_lagrangian_fit(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                         const std::vector<HostLagrangianLayer<T>>& hidden, const T* head,
                                         T* grad_head);

/// The model's step itself, differentiable in its inputs: x_next [B, 2N] from the same inputs
/// (`x_next`, `delta_scale` and `is_angle` of `in` unused), and, given the adjoint of x_next, the
/// adjoints of the network input's jet and of x (what dreaming backpropagates to the actor and
/// the imagined states). The parameters' gradients are not formed (layers' grad pointers unused).
/// Returns false where a number is not finite.
template <class T>
bool host_lagrangian_step(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                          const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* x_next);

/// Adjoints, overwritten: z_bar [B, F], tangents_bar [B, K, F], curvatures_bar [B, F, K, K]
/// (skipped when in.curvatures is null), jacobian_q_bar [B, F, N], x_bar [B, 2N]; where
/// host_lagrangian_step_backward returns false, partly written.
template <class T>
struct HostLagrangianInputAdjoints {
  T* z_bar;
  T* tangents_bar;
  T* curvatures_bar;
  T* jacobian_q_bar;
  T* x_bar;
  T* force_bar = nullptr;  // [B, N] the force's adjoint (stages whose inputs have a force), or nullptr
};

template <class T>
bool host_lagrangian_step_backward(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                   const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* x_next_bar,
                                   const HostLagrangianInputAdjoints<T>& out);

/// One integrator stage, for the integrators the fused step does not serve (RK4 composes four):
/// q̈ [B, N] alone from the same inputs (`x` and the targets of `in` unused). Rows whose q̈ is
/// not finite come out NaN (the fit's caller drops them, as the reference does). `penalty`: also
/// the mass penalty's mean relu(−λ_min(sym M))² over the rows (a λ that is not finite counts 0).
/// With `record`, the forward's tape is kept there for the backward (the fit's one backward);
/// without, the backward evaluates the forward again (dreaming's many stages would hold hundreds
/// of megabytes).
struct HostLagrangianStepRecord {
  virtual ~HostLagrangianStepRecord() = default;
};
struct HostLagrangianStage {
  std::int64_t indefinite = 0, failed = 0;  // rows whose M + εI is not positive definite; whose q̈ is not finite
  double penalty = 0;
};
template <class T>
HostLagrangianStage host_lagrangian_accelerations(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                                  const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* qdd,
                                                  bool penalty, std::unique_ptr<HostLagrangianStepRecord>* record = nullptr);

/// Given q̈'s adjoint [B, N] and the penalty's, the adjoints of the network input's jet (x_bar of
/// `out` unused) and, where `grad_head` is given, the parameters' gradients added to the layers'
/// grad pointers and to grad_head. Rows whose q̈ is not finite get NaN adjoints.
template <class T>
void host_lagrangian_accelerations_backward(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                            const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* qdd_bar,
                                            double penalty_bar, const HostLagrangianInputAdjoints<T>& out, T* grad_head,
                                            const HostLagrangianStepRecord* record = nullptr);

}  // namespace athletes
