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

#include "athletes/numerics/allocator.hpp"
#include "athletes/numerics/blas.hpp"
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

TEST_CASE("free memory beyond its budget goes back to the kernel between iterations", "[runtime][allocator]") {
  if (!dlsym(RTLD_DEFAULT, "mallctl")) {
    SUCCEED("not running under jemalloc");
    return;
  }
  athletes::release_free_memory(0);
  CHECK(athletes::kept_free_bytes() == 0);
  // Blocks of varying size, touched, then freed: jemalloc keeps them (our executables set
  // dirty_decay_ms:-1), so the resident size stays up.
  auto churn = [](std::size_t megabytes) {
    std::vector<char*> blocks;
    for (std::size_t i = 0; i < megabytes / 4; ++i) {
      const std::size_t n = (4u << 20) + i * 4096;
      char* p = static_cast<char*>(std::malloc(n));
      std::memset(p, 1, n);
      blocks.push_back(p);
    }
    for (char* p : blocks) std::free(p);
  };
  const long before = resident_bytes();
  // Within the budget the pages stay for the next iteration to reuse...
  const std::size_t half = athletes::kKeptFreeBytes / 2;
  churn(half >> 20);
  const std::size_t kept_small = athletes::kept_free_bytes();
  CHECK(kept_small >= half);
  CHECK(kept_small <= athletes::kKeptFreeBytes);
  athletes::release_free_memory();
  CHECK(athletes::kept_free_bytes() == kept_small);
  const long small = resident_bytes();
  CHECK(small - before > static_cast<long>(half) - (4l << 20));
  // ...beyond it they all go back.
  churn(256);
  const long kept = resident_bytes();
  CHECK(athletes::kept_free_bytes() > athletes::kKeptFreeBytes);
  athletes::release_free_memory();
  const long after = resident_bytes();
  INFO("resident MB: before " << before / 1e6 << ", after half the budget " << small / 1e6 << ", after 256 MB " << kept / 1e6 << ", after release "
                              << after / 1e6);
  CHECK(athletes::kept_free_bytes() == 0);
  CHECK(kept - after > (240l << 20));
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
