// The run-time library fixes: OpenBLAS's kernels on CPUs it misdetects, and jemalloc's free pages
// returned between iterations.
#include <catch2/catch.hpp>
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "athletes/allocator.hpp"
#include "athletes/blas.hpp"
#include "support/helpers.hpp"

namespace {

// Resident bytes of this process.
long resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

}  // namespace

TEST_CASE("OpenBLAS runs the kernels the CPU supports, not a generic fallback", "[runtime][blas]") {
  using Name = char* (*)();
  auto corename = reinterpret_cast<Name>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  if (!corename) SUCCEED("not linked against OpenBLAS");
  else {
    const std::string what = athletes::select_blas_kernels();
    INFO(what);
    const std::string core = corename();
    __builtin_cpu_init();
    const bool user_chose = what.find("(OPENBLAS_CORETYPE)") != std::string::npos;  // respected as it is
    if (__builtin_cpu_supports("avx2") && !user_chose) {
      CHECK(core != "Prescott");
      CHECK(core != "Core2");
      CHECK(core != "Nehalem");
    }
    // Selecting again changes nothing.
    athletes::select_blas_kernels();
    CHECK(std::string(corename()) == core);
  }
}

TEST_CASE("free memory goes back to the kernel between iterations", "[runtime][allocator]") {
  if (!dlsym(RTLD_DEFAULT, "mallctl")) {
    SUCCEED("not running under jemalloc");
    return;
  }
  athletes::release_free_memory();
  const long before = resident_bytes();
  {
    // 256 MB in blocks of varying size, touched, then freed: jemalloc keeps them (our
    // executables set dirty_decay_ms:-1), so the resident size stays up...
    std::vector<char*> blocks;
    for (int i = 0; i < 64; ++i) {
      const std::size_t n = (4u << 20) + static_cast<std::size_t>(i) * 4096;
      char* p = static_cast<char*>(std::malloc(n));
      std::memset(p, 1, n);
      blocks.push_back(p);
    }
    for (char* p : blocks) std::free(p);
  }
  const long kept = resident_bytes();
  CHECK(kept - before > (200l << 20));
  // ...until the runner returns them.
  athletes::release_free_memory();
  const long after = resident_bytes();
  INFO("resident MB: before " << before / 1e6 << ", after freeing " << kept / 1e6 << ", after release " << after / 1e6);
  CHECK(kept - after > (200l << 20));
}

TEST_CASE("OSMesa is loaded only when a MuJoCo picture is drawn, not by every process", "[runtime][render]") {
  // The loader's own account of what `athletes --help` maps: OSMesa (and its LLVM) must not be
  // among them — they cost every process ~0.1 s of start-up.
  auto r = athletes::testing::run_command("LD_DEBUG=libs " + athletes::testing::cli() + " --help");
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.output.find("libtorch_cpu") != std::string::npos);  // the loader did report
  CHECK(r.output.find("libOSMesa") == std::string::npos);
  CHECK(r.output.find("libLLVM") == std::string::npos);
}
