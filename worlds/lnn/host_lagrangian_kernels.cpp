// The LNNc host kernels (host_lagrangian_fit.hpp), compiled once per instruction set: the build
// targets plain x86-64, where the passes' loops over the units ran four floats at a time (SSE);
// with AVX-512 they run sixteen. Each set's copy lives in a namespace of its own, its functions
// carrying the set as a target attribute (not -march on the file: the inline functions and
// templates it instantiates from other headers would then be AVX-512 code the linker may keep for
// every caller), and the entry points dispatch on the problem's `isa`. Measured (bench/lnn_step,
// alternating, a loaded machine): the Hopper-size fit step 168-173 against 200-202 ms, Pendulum's
// 0.41 against 0.47-0.48 ms; dreaming's step 8.5-9.1 against 9.9 ms (bench/world_model_predict).
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "worlds/lnn/host_lagrangian_passes.hpp"

namespace athletes {
namespace host_lagrangian {

template <class T>
struct TapeRecord final : HostLagrangianStepRecord {
  Tape<T> tape;
};

namespace baseline {
#define ATHLETES_LNN_TARGET
#include "worlds/lnn/host_lagrangian_passes.inc"
#include "worlds/lnn/host_lagrangian_entries.inc"
#undef ATHLETES_LNN_TARGET
}  // namespace baseline

#if defined(__x86_64__) && defined(__GNUC__)
#define ATHLETES_LNN_AVX512 1
namespace avx512 {
#define ATHLETES_LNN_TARGET __attribute__((target("arch=x86-64-v4")))
#include "worlds/lnn/host_lagrangian_passes.inc"
#include "worlds/lnn/host_lagrangian_entries.inc"
#undef ATHLETES_LNN_TARGET
}  // namespace avx512
#endif

// The set's copy of `entry`, called with `args`.
#ifdef ATHLETES_LNN_AVX512
#define ATHLETES_LNN_DISPATCH(isa, entry, ...) \
  ((isa) == HostLagrangianIsa::avx512 ? host_lagrangian::avx512::entry(__VA_ARGS__) : host_lagrangian::baseline::entry(__VA_ARGS__))
#else
#define ATHLETES_LNN_DISPATCH(isa, entry, ...) host_lagrangian::baseline::entry(__VA_ARGS__)
#endif

HostLagrangianIsa choose_isa() {
  const char* asked = std::getenv("ATHLETES_LNN_KERNELS");
  const std::string name = asked ? asked : "";
  if (name == "baseline") return HostLagrangianIsa::baseline;
  if (name == "avx512") {
    if (!host_lagrangian_isa_supported(HostLagrangianIsa::avx512))
      throw std::runtime_error("ATHLETES_LNN_KERNELS=avx512, but this CPU (or build) has no AVX-512 (x86-64-v4)");
    return HostLagrangianIsa::avx512;
  }
  if (!name.empty()) throw std::runtime_error("ATHLETES_LNN_KERNELS=" + name + ": expected `baseline` or `avx512` (or unset: the best supported)");
  return host_lagrangian_isa_supported(HostLagrangianIsa::avx512) ? HostLagrangianIsa::avx512 : HostLagrangianIsa::baseline;
}

}  // namespace host_lagrangian

bool host_lagrangian_isa_supported(HostLagrangianIsa isa) {
  if (isa == HostLagrangianIsa::baseline) return true;
#ifdef ATHLETES_LNN_AVX512
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v4");
#else
  return false;
#endif
}

HostLagrangianIsa host_lagrangian_isa() {
  static const HostLagrangianIsa chosen = host_lagrangian::choose_isa();
  return chosen;
}

template <class T>
HostLagrangianResult host_lagrangian_fit(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                         const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* grad_head) {
  return ATHLETES_LNN_DISPATCH(problem.isa, fit<T>, problem, in, hidden, head, grad_head);
}

template <class T>
bool host_lagrangian_step(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                          const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* x_next) {
  return ATHLETES_LNN_DISPATCH(problem.isa, step<T>, problem, in, hidden, head, x_next);
}

template <class T>
bool host_lagrangian_step_backward(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                   const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* x_next_bar,
                                   const HostLagrangianInputAdjoints<T>& out) {
  return ATHLETES_LNN_DISPATCH(problem.isa, step_backward<T>, problem, in, hidden, head, x_next_bar, out);
}

template <class T>
HostLagrangianStage host_lagrangian_accelerations(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                                  const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, T* qdd,
                                                  bool penalty, std::unique_ptr<HostLagrangianStepRecord>* record) {
  return ATHLETES_LNN_DISPATCH(problem.isa, accelerations<T>, problem, in, hidden, head, qdd, penalty, record);
}

template <class T>
void host_lagrangian_accelerations_backward(const HostLagrangianProblem& problem, const HostLagrangianInputs<T>& in,
                                            const std::vector<HostLagrangianLayer<T>>& hidden, const T* head, const T* qdd_bar,
                                            double penalty_bar, const HostLagrangianInputAdjoints<T>& out, T* grad_head,
                                            const HostLagrangianStepRecord* record) {
  ATHLETES_LNN_DISPATCH(problem.isa, accelerations_backward<T>, problem, in, hidden, head, qdd_bar, penalty_bar, out, grad_head, record);
}

#define ATHLETES_LNN_INSTANTIATE(T)                                                                                               \
  template HostLagrangianResult host_lagrangian_fit<T>(const HostLagrangianProblem&, const HostLagrangianInputs<T>&,              \
                                                       const std::vector<HostLagrangianLayer<T>>&, const T*, T*);                \
  template bool host_lagrangian_step<T>(const HostLagrangianProblem&, const HostLagrangianInputs<T>&,                             \
                                        const std::vector<HostLagrangianLayer<T>>&, const T*, T*);                                \
  template bool host_lagrangian_step_backward<T>(const HostLagrangianProblem&, const HostLagrangianInputs<T>&,                    \
                                                 const std::vector<HostLagrangianLayer<T>>&, const T*, const T*,                  \
                                                 const HostLagrangianInputAdjoints<T>&);                                          \
  template HostLagrangianStage host_lagrangian_accelerations<T>(const HostLagrangianProblem&, const HostLagrangianInputs<T>&,     \
                                                                const std::vector<HostLagrangianLayer<T>>&, const T*, T*, bool,   \
                                                                std::unique_ptr<HostLagrangianStepRecord>*);                      \
  template void host_lagrangian_accelerations_backward<T>(const HostLagrangianProblem&, const HostLagrangianInputs<T>&,          \
                                                          const std::vector<HostLagrangianLayer<T>>&, const T*, const T*, double, \
                                                          const HostLagrangianInputAdjoints<T>&, T*, const HostLagrangianStepRecord*);
ATHLETES_LNN_INSTANTIATE(float)
ATHLETES_LNN_INSTANTIATE(double)

}  // namespace athletes
