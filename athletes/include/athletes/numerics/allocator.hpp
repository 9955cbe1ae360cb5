#pragma once
#include <cstddef>

namespace athletes {

/// The free pages a process keeps for reuse before release_free_memory() returns them. Measured
/// on the default run (50k steps): with 32 MB one iteration's churn exceeded it and every
/// iteration returned its pages (7.4–8.3 s of system time, as returning always); 64 MB returned
/// rarely (0.7 s) with the peak at 275 MB; 128 MB let the peak reach 328–340 MB on two seeds of
/// five. Returning at every iteration: 260–262 MB.
inline constexpr std::size_t kKeptFreeBytes = std::size_t{64} << 20;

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
