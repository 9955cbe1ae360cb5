#include "athletes/allocator.hpp"

#include <dlfcn.h>

#include <cstddef>
#include <string>

namespace athletes {

void release_free_memory() {
  using Mallctl = int (*)(const char*, void*, std::size_t*, void*, std::size_t);
  // Looked up, not linked: plugins and embedders may run under another allocator.
  static const auto mallctl = reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl"));
  if (!mallctl) return;
  // MALLCTL_ARENAS_ALL (4096): every arena's free pages back to the kernel.
  static const std::string purge_all = "arena." + std::to_string(4096) + ".purge";
  mallctl(purge_all.c_str(), nullptr, nullptr, nullptr, 0);
}

}  // namespace athletes
