cmake_minimum_required(VERSION 3.25)
project(Athletes VERSION 0.1.0 DESCRIPTION "Physics-informed model-based reinforcement learning on libtorch" LANGUAGES CXX)

option(ATHLETES_BUILD_TESTS "Build the test suite" ON)
option(ATHLETES_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(ATHLETES_USE_JEMALLOC "Link jemalloc into the executables" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # one flag set for all targets, so they can share one PCH
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
find_package(Torch REQUIRED CONFIG)
find_package(yaml-cpp REQUIRED CONFIG)
find_package(spdlog REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(Boost 1.81 REQUIRED CONFIG)  # header-only Boost.PFR
find_package(BLAS REQUIRED)  # HostMlp's products (the BLAS libtorch itself uses on Debian)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JEMALLOC IMPORTED_TARGET jemalloc)

# Physics must be bit-exact with Gymnasium: no FMA contraction, no fast-math.
add_compile_options(-ffp-contract=off -Wall -Wextra -Wno-unused-parameter
  -Wno-restrict -Wno-stringop-overflow)  # GCC 12 false positives inside std::string at -O3

# ---- the core library: framework, algorithms, world models, environments -------------------------
# One shared library holds every in-tree component. Self-registering objects survive linking that
# way (a static library would drop them), and plugins link against the same registries.
file(GLOB_RECURSE ATHLETES_SOURCES CONFIGURE_DEPENDS
  athletes/src/*.cpp algorithms/*.cpp worlds/*.cpp environments/*.cpp)
list(FILTER ATHLETES_SOURCES EXCLUDE REGEX "athletes/src/cli/")
add_library(athletes SHARED ${ATHLETES_SOURCES})
add_library(Athletes::athletes ALIAS athletes)
target_include_directories(athletes PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/athletes/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/athletes/components>)
# torch PUBLIC: its -D_GLIBCXX_USE_CXX11_ABI flag must reach every target.
target_link_libraries(athletes PUBLIC torch yaml-cpp spdlog::spdlog Boost::headers PRIVATE BLAS::BLAS ${CMAKE_DL_LIBS})
set_source_files_properties(athletes/src/config/compose.cpp PROPERTIES COMPILE_DEFINITIONS
  "ATHLETES_SOURCE_CONFIG_DIR=\"${PROJECT_SOURCE_DIR}/configs\";ATHLETES_INSTALL_CONFIG_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/athletes/configs\"")
# The one shared precompiled header holds <torch/torch.h>: a TU that needs torch costs ~30 s
# without it and ~10 s with it. Loading it costs ~8 s, so TUs that need no torch (the config
# core, the command line, their tests) skip it: athletes_light_sources() marks them.
target_precompile_headers(athletes PRIVATE athletes/src/pch.hpp)
set_target_properties(athletes PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  DEFINE_SYMBOL "")  # no athletes_EXPORTS macro: every target compiles with the same macros and shares the PCH
function(athletes_light_sources)
  set_source_files_properties(${ARGN} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endfunction()
function(athletes_share_pch target)
  # Executables would get -fPIE where the library's PCH was built with -fPIC; GCC then rejects it.
  target_compile_options(${target} PRIVATE -fPIC)
  target_precompile_headers(${target} REUSE_FROM athletes)
endfunction()
file(GLOB ATHLETES_LIGHT_SOURCES athletes/src/config/*.cpp athletes/src/cli/*_command.cpp athletes/src/cli/common.cpp athletes/src/cli/main.cpp)
list(FILTER ATHLETES_LIGHT_SOURCES EXCLUDE REGEX "eval_plot")
athletes_light_sources(${ATHLETES_LIGHT_SOURCES}
  athletes/src/registry.cpp athletes/src/build_context.cpp athletes/src/log.cpp athletes/src/plugin.cpp
  athletes/src/space.cpp athletes/src/run_directory.cpp athletes/src/csv.cpp athletes/src/plot.cpp athletes/src/blas.cpp
  athletes/src/allocator.cpp athletes/src/nn/vector_kernels.cpp athletes/src/nn/host_mlp.cpp)
# Layer-wide loops (vector_kernels.hpp): allowed to vectorise and contract; NaNs still propagate.
set_source_files_properties(athletes/src/nn/vector_kernels.cpp PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=fast")

function(athletes_link_allocator target)
  if(ATHLETES_USE_JEMALLOC AND JEMALLOC_FOUND)
    # --no-as-needed: nothing calls jemalloc by name, it replaces malloc by being linked first.
    target_link_options(${target} PRIVATE "LINKER:--no-as-needed")
    target_link_libraries(${target} PRIVATE PkgConfig::JEMALLOC)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/jemalloc_config.cpp)
    athletes_light_sources(${PROJECT_SOURCE_DIR}/cmake/jemalloc_config.cpp)
  endif()
endfunction()

# ---- the command -----------------------------------------------------------------------------------
file(GLOB ATHLETES_CLI_SOURCES CONFIGURE_DEPENDS athletes/src/cli/*.cpp)
add_executable(athletes-cli ${ATHLETES_CLI_SOURCES})
set_target_properties(athletes-cli PROPERTIES OUTPUT_NAME athletes INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(athletes-cli PRIVATE athletes CLI11::CLI11)
athletes_share_pch(athletes-cli)
athletes_link_allocator(athletes-cli)

# ---- tests, benchmarks -----------------------------------------------------------------------------
if(ATHLETES_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ATHLETES_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# Examples built in the tree (examples/custom_agent is built against the installed package instead).
add_executable(switch_example examples/switch/switch_example.cpp)
target_link_libraries(switch_example PRIVATE athletes)
athletes_share_pch(switch_example)
athletes_link_allocator(switch_example)
if(ATHLETES_BUILD_TESTS)
  add_test(NAME "switch example: an agent alternates real and surrogate segments" COMMAND switch_example --quick)
  set_tests_properties("switch example: an agent alternates real and surrogate segments" PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()

# ---- install and the exported CMake package (find_package(Athletes)) --------------------------------
install(TARGETS athletes athletes-cli EXPORT AthletesTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY athletes/include/athletes DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir algorithms worlds environments)
  install(DIRECTORY ${dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/athletes/components FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/athletes/configs)
install(EXPORT AthletesTargets NAMESPACE Athletes:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/AthletesConfig.cmake.in ${PROJECT_BINARY_DIR}/AthletesConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/AthletesConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/AthletesConfig.cmake ${PROJECT_BINARY_DIR}/AthletesConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
