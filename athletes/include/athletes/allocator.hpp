#pragma once

namespace athletes {

/// Our executables configure jemalloc to keep freed pages (cmake/jemalloc_config.cpp): returning
/// them made every later large allocation page-fault afresh (a 5M-float product: 12 ms instead of
/// 2.5 ms). Kept pages are reused only by allocations that fit them, so a long run of varying
/// sizes grew to 6.5 GB resident. Runners call this between iterations: it returns what is free
/// now, so the resident size stays bounded by one iteration's peak. A no-op without jemalloc.
void release_free_memory();

}  // namespace athletes
