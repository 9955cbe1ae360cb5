#pragma once
// Helpers the physics templates call unqualified, for double and for at::Tensor, so one
// definition of each environment's equations serves the real step and the differentiable model.
#include <algorithm>
#include <cmath>

namespace at {
class Tensor;
}

namespace athletes::classic {

using std::cos;
using std::sin;

/// np.clip / min(max(x, lo), hi): lo wins over hi, exactly as Gymnasium writes it.
inline double clip(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
at::Tensor clip(const at::Tensor& x, double lo, double hi);

// libm's pow under another name: GCC folds pow(x, 2.0) into x*x, but glibc's pow is not always
// correctly rounded (pow(1.416289207033237, 2) is one ulp off x*x) and Python's `x**2` calls it.
extern "C" double athletes_libm_pow(double, double) __asm__("pow");

/// a || b, elementwise for tensors (Gymnasium's termination rules, written once).
inline bool either(bool a, bool b) { return a || b; }
at::Tensor either(const at::Tensor& a, const at::Tensor& b);

/// Python's / NumPy's `x**2`: libm pow for doubles, a product for tensors.
inline double py_square(double x) { return athletes_libm_pow(x, 2.0); }
at::Tensor py_square(const at::Tensor& x);

}  // namespace athletes::classic
