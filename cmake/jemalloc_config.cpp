// jemalloc's options, read when the allocator starts. Returning freed pages to the kernel made
// every later large allocation page-fault afresh on these VMs (a 1 GB tensor: 3 s to touch; the
// Table 4.1 Hessian went from 0.44 s to 5 s). Keep freed pages for reuse instead: the resident
// size stays at the process's peak, which is what we measure and bound anyway.
extern "C" {
const char* malloc_conf = "dirty_decay_ms:-1,muzzy_decay_ms:-1";
}
