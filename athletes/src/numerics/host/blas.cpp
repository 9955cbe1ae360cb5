#include "athletes/numerics/blas.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <set>

namespace athletes {
namespace {

// The best OpenBLAS core type this CPU runs, or null when nothing beats the generic ones.
const char* supported_core_type() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512cd"))
    return "SkylakeX";
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return "Haswell";
  if (__builtin_cpu_supports("avx")) return "Sandybridge";
#endif
  return nullptr;
}

std::string select_once() {
  using Name = char* (*)();
  using Hook = void (*)();
  auto corename = reinterpret_cast<Name>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  auto quit = reinterpret_cast<Hook>(dlsym(RTLD_DEFAULT, "gotoblas_dynamic_quit"));
  auto init = reinterpret_cast<Hook>(dlsym(RTLD_DEFAULT, "gotoblas_dynamic_init"));
  if (!corename || !quit || !init) return "BLAS: not a dynamic-arch OpenBLAS, kernels left as they are";
  const std::string chosen = corename() ? corename() : "";
  if (std::getenv("OPENBLAS_CORETYPE")) return "OpenBLAS kernels: " + chosen + " (OPENBLAS_CORETYPE)";
  // The generic fallbacks of OpenBLAS's x86 detection.
  static const std::set<std::string> fallbacks{"Prescott", "Core2", "Nehalem", "Penryn", "Dunnington", "Katmai", "Northwood", "Banias"};
  const char* better = supported_core_type();
  if (!better || !fallbacks.count(chosen)) return "OpenBLAS kernels: " + chosen;
  // gotoblas_dynamic_init reads OPENBLAS_CORETYPE; quit only forgets the current table.
  ::setenv("OPENBLAS_CORETYPE", better, 0);
  quit();
  init();
  return "OpenBLAS kernels: " + std::string(corename() ? corename() : "?") + " (it had fallen back to " + chosen + ")";
}

}  // namespace

std::string select_blas_kernels() {
  static std::once_flag once;
  static std::string what;
  std::call_once(once, [] { what = select_once(); });
  return what;
}

}  // namespace athletes
