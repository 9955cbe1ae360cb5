#include "athletes/allocator.hpp"

#include <dlfcn.h>

#include <cstddef>

namespace athletes {

void release_free_memory() {
  using Mallctl = int (*)(const char*, void*, std::size_t*, void*, std::size_t);
  // Looked up, not linked: plugins and embedders may run under another allocator.
  static const auto mallctl = reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl"));
  if (!mallctl) return;
  // Arena index 4096 is MALLCTL_ARENAS_ALL: every arena's free pages back to the kernel.
  mallctl("arena.4096.purge", nullptr, nullptr, nullptr, 0);
}

}  // namespace athletes
