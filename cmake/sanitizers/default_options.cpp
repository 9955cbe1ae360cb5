// The sanitizers' run-time defaults, linked into every executable of an ATHLETES_SANITIZE or
// ATHLETES_FUZZ build (ASAN_OPTIONS and friends still override them): any report ends the
// program with an error, and the one-time allocations of the libraries we do not build
// (libtorch's operator registries, OpenBLAS's and OpenMP's thread pools) are not leaks of ours.
extern "C" const char* __asan_default_options() { return "halt_on_error=1:detect_leaks=1:detect_odr_violation=0"; }
extern "C" const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libtorch\nleak:libc10\nleak:libprotobuf\nleak:libopenblas\nleak:libgomp\nleak:libyaml-cpp\n";
}
