#pragma once
#include <cstddef>

namespace athletes {

/// The free pages a process keeps for reuse before release_free_memory() returns them: above one
/// iteration's churn of the default run (its peak rose by 17 MB when nothing was ever returned),
/// well below what unbounded keeping grew to (6.5 GB).
inline constexpr std::size_t kKeptFreeBytes = std::size_t{128} << 20;

/// Our executables configure jemalloc to keep freed pages (cmake/jemalloc_config.cpp): returning
/// them made every later large allocation page-fault afresh (a 5M-float product: 12 ms instead of
/// 2.5 ms). Kept pages are reused only by allocations that fit them, so a long run of varying
/// sizes grew to 6.5 GB resident. Runners call this between iterations and long fits every so
/// many steps: where more than `keep` bytes of free pages are kept, all of them go back to the
/// kernel, so the resident size stays within `keep` of what is live at the peak, while one
/// iteration's working set is not faulted in afresh by the next (returning it every iteration
/// cost ~10 % of the default run, measured). A no-op without jemalloc.
void release_free_memory(std::size_t keep = kKeptFreeBytes);

/// The free pages jemalloc keeps now, in bytes (0 without jemalloc or its statistics).
std::size_t kept_free_bytes();

}  // namespace athletes
