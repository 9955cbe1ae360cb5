#pragma once
#include <string>

namespace athletes {

/// OpenBLAS picks its kernels from the CPU's model number, and on virtual machines that report a
/// generic "Intel Xeon Processor" it falls back to its Prescott (SSE3) kernels: float32 matrix
/// products ran 2.5x slower than with the AVX-512 kernels on this project's CI machines. When the
/// running OpenBLAS chose such a fallback although the CPU has AVX2/AVX-512, this re-initialises
/// it with the kernels the CPU supports. A user's OPENBLAS_CORETYPE is respected; other BLAS
/// libraries are left alone. Runs once per process, before any BLAS call is in flight; returns
/// what it did (for the log).
std::string select_blas_kernels();

}  // namespace athletes
