#include "athletes/numerics/allocator.hpp"

#include <dlfcn.h>

#include <cstdint>
#include <optional>

namespace athletes {
namespace {

using Mallctl = int (*)(const char*, void*, std::size_t*, void*, std::size_t);

// Looked up, not linked: plugins and embedders may run under another allocator.
Mallctl process_mallctl() {
  static const auto mallctl = reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl"));
  return mallctl;
}

// Every arena's dirty (freed, kept) pages in bytes; nullopt where jemalloc keeps no statistics.
std::optional<std::size_t> dirty_bytes(Mallctl mallctl) {
  std::uint64_t epoch = 1;
  std::size_t size = sizeof(epoch);
  if (mallctl("epoch", &epoch, &size, &epoch, size) != 0) return std::nullopt;  // refreshes the statistics
  std::size_t pages = 0, page = 0;
  size = sizeof(pages);
  // Arena index 4096 is MALLCTL_ARENAS_ALL.
  if (mallctl("stats.arenas.4096.pdirty", &pages, &size, nullptr, 0) != 0) return std::nullopt;
  size = sizeof(page);
  if (mallctl("arenas.page", &page, &size, nullptr, 0) != 0) return std::nullopt;
  return pages * page;
}

}  // namespace

std::size_t kept_free_bytes() {
  const Mallctl mallctl = process_mallctl();
  return mallctl ? dirty_bytes(mallctl).value_or(0) : 0;
}

void release_free_memory(std::size_t keep) {
  const Mallctl mallctl = process_mallctl();
  if (!mallctl) return;
  // Without statistics the kept size is unknown: then everything goes back, as with keep 0.
  const std::optional<std::size_t> kept = keep > 0 ? dirty_bytes(mallctl) : std::nullopt;
  if (kept && *kept <= keep) return;
  mallctl("arena.4096.purge", nullptr, nullptr, nullptr, 0);
}

}  // namespace athletes
