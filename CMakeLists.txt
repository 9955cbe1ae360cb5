cmake_minimum_required(VERSION 3.25)
project(Athletes VERSION 0.1.0 DESCRIPTION "Physics-informed model-based reinforcement learning on libtorch" LANGUAGES CXX)

option(ATHLETES_BUILD_TESTS "Build the test suite" ON)
option(ATHLETES_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(ATHLETES_USE_JEMALLOC "Link jemalloc into the executables" ON)
option(ATHLETES_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (jemalloc off)" OFF)
option(ATHLETES_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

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
# Debian's libmujoco-dev (2.2.2) for the MuJoCo environments. Its CMake package names a qhull
# include folder no package of its dependencies installs, so the library is found directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
add_library(athletes_mujoco INTERFACE)
# Pictures (athletes render): cairo draws classic control and captions, giflib writes the
# animation, OSMesa gives MuJoCo's renderer an offscreen OpenGL context without a display.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(GIF 5 REQUIRED)
target_include_directories(athletes_mujoco SYSTEM INTERFACE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(athletes_mujoco INTERFACE ${MUJOCO_LIBRARY})

# Physics must be bit-exact with Gymnasium: no FMA contraction, no fast-math.
add_compile_options(-ffp-contract=off -Wall -Wextra -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict -Wno-stringop-overflow)  # GCC 12 false positives inside std::string at -O3
endif()
if(ATHLETES_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(ATHLETES_USE_JEMALLOC OFF)
endif()
if(ATHLETES_SANITIZE)
  # The whole tree, tests included; libtorch itself is not instrumented. jemalloc would replace
  # the sanitizer's allocator, so it is left out.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  set(ATHLETES_USE_JEMALLOC OFF)
endif()

# ---- the layers -------------------------------------------------------------------------------------
#   config (no torch) → numerics (host: no torch; the rest: torch) → core (base: no torch
#   headers beyond c10's small ones; core: torch) → tools → environments, worlds (siblings)
#   → algorithms
# The core's headers are three rooms: athletes/numerics/ (products, vector kernels, host MLPs,
# jets, BLAS and allocator set-up: nothing of the component core), athletes/ itself (the component
# core: registry, plugins, spaces, agents, environments, rollouts, runners, run files) and
# athletes/tools/ (experiments, plots, GIFs, policy export: used by the command, never by the core).
# Each layer is an OBJECT library that sees only its own headers and those of the layers under it:
# the build tree holds an include view per layer (links to the folders it may include), so an
# upward include does not compile. The objects of every layer make the one shared library the
# command, tests and plugins link (a static library would drop the self-registering objects).
set(ATHLETES_VIEWS ${PROJECT_BINARY_DIR}/include-views)
function(athletes_include_view name)  # folders of the source tree, seen at their paths below athletes/include or the root
  foreach(dir ${ARGN})
    string(REGEX REPLACE "^athletes/include/" "" seen_as ${dir})
    get_filename_component(parent ${ATHLETES_VIEWS}/${name}/${seen_as} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    if(NOT EXISTS ${ATHLETES_VIEWS}/${name}/${seen_as})
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${ATHLETES_VIEWS}/${name}/${seen_as} SYMBOLIC)
    endif()
  endforeach()
endfunction()
athletes_include_view(config athletes/include/athletes/config)  # as athletes/config/...
athletes_include_view(numerics athletes/include/athletes/config athletes/include/athletes/numerics)
# The component core sees config, numerics, nn, optim and its own headers, not tools/.
file(GLOB ATHLETES_CORE_HEADERS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} athletes/include/athletes/*.hpp)
athletes_include_view(core athletes/include/athletes/config athletes/include/athletes/numerics athletes/include/athletes/nn
  athletes/include/athletes/optim ${ATHLETES_CORE_HEADERS})
athletes_include_view(environments environments)
athletes_include_view(worlds worlds)
athletes_include_view(algorithms algorithms environments worlds)

function(athletes_layer name)  # athletes_layer(NAME SOURCES... [VIEW view] [PCH own|shared|none])
  cmake_parse_arguments(L "" "VIEW;PCH" "SOURCES;DEPENDS" ${ARGN})
  add_library(${name} OBJECT ${L_SOURCES})
  target_link_libraries(${name} PUBLIC ${L_DEPENDS})
  if(L_VIEW)
    target_include_directories(${name} PRIVATE ${ATHLETES_VIEWS}/${L_VIEW})
  endif()
  if(L_PCH STREQUAL "own")
    target_precompile_headers(${name} PRIVATE ${PROJECT_SOURCE_DIR}/athletes/src/pch.hpp)
  elseif(L_PCH STREQUAL "shared")
    target_precompile_headers(${name} REUSE_FROM athletes_core)
  endif()
endfunction()

file(GLOB_RECURSE ATHLETES_CONFIG_SOURCES CONFIGURE_DEPENDS athletes/src/config/*.cpp)
file(GLOB_RECURSE ATHLETES_BASE_SOURCES CONFIGURE_DEPENDS athletes/src/base/*.cpp)
file(GLOB ATHLETES_NUMERICS_HOST_SOURCES CONFIGURE_DEPENDS athletes/src/numerics/host/*.cpp)
file(GLOB ATHLETES_NUMERICS_SOURCES CONFIGURE_DEPENDS athletes/src/numerics/*.cpp)
file(GLOB_RECURSE ATHLETES_TOOLS_SOURCES CONFIGURE_DEPENDS athletes/src/tools/*.cpp)
file(GLOB_RECURSE ATHLETES_CORE_SOURCES CONFIGURE_DEPENDS athletes/src/*.cpp)
list(FILTER ATHLETES_CORE_SOURCES EXCLUDE REGEX "athletes/src/(config|base|cli|numerics|tools)/")
file(GLOB_RECURSE ATHLETES_ENVIRONMENT_SOURCES CONFIGURE_DEPENDS environments/*.cpp)
file(GLOB_RECURSE ATHLETES_WORLD_SOURCES CONFIGURE_DEPENDS worlds/*.cpp)
file(GLOB_RECURSE ATHLETES_ALGORITHM_SOURCES CONFIGURE_DEPENDS algorithms/*.cpp)

# The config layer: YAML, strict decoding, composition. It sees only athletes/config/ (no core
# header, so no torch either); the layers above see all of athletes/include.
athletes_layer(athletes_config SOURCES ${ATHLETES_CONFIG_SOURCES} DEPENDS yaml-cpp Boost::headers VIEW config PCH none)
add_library(athletes_config_headers INTERFACE)
target_include_directories(athletes_config_headers INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/athletes/include>)
target_link_libraries(athletes_config_headers INTERFACE yaml-cpp Boost::headers)
set_source_files_properties(athletes/src/config/compose.cpp PROPERTIES COMPILE_DEFINITIONS
  "ATHLETES_SOURCE_CONFIG_DIR=\"${PROJECT_SOURCE_DIR}/configs\";ATHLETES_INSTALL_CONFIG_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/athletes/configs\"")
# The core: interfaces, the registry, rollouts, runners, run files. torch PUBLIC: its
# -D_GLIBCXX_USE_CXX11_ABI flag must reach every target.
add_library(athletes_core_headers INTERFACE)
target_link_libraries(athletes_core_headers INTERFACE athletes_config_headers torch spdlog::spdlog)
# What the numerics and the component core build against, without the include path that would
# show them every header of athletes/include: their views give them the rooms they may use.
add_library(athletes_core_dependencies INTERFACE)
target_link_libraries(athletes_core_dependencies INTERFACE torch spdlog::spdlog yaml-cpp Boost::headers)
athletes_layer(athletes_numerics_host SOURCES ${ATHLETES_NUMERICS_HOST_SOURCES} DEPENDS athletes_core_dependencies VIEW numerics PCH none)
athletes_layer(athletes_base SOURCES ${ATHLETES_BASE_SOURCES} DEPENDS athletes_core_dependencies VIEW core PCH none)
# Layer-wide loops (vector_kernels.hpp): allowed to vectorise and contract; NaNs still propagate.
set_source_files_properties(athletes/src/numerics/host/vector_kernels.cpp PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=fast")
# The one precompiled header holds <torch/torch.h>: a TU that needs torch costs ~30 s without it
# and ~10 s with it; targets without torch work have none (loading it costs ~8 s).
athletes_layer(athletes_core SOURCES ${ATHLETES_CORE_SOURCES} DEPENDS athletes_core_dependencies VIEW core PCH own)
athletes_layer(athletes_numerics SOURCES ${ATHLETES_NUMERICS_SOURCES} DEPENDS athletes_core_dependencies VIEW numerics PCH shared)
athletes_layer(athletes_tools SOURCES ${ATHLETES_TOOLS_SOURCES} DEPENDS athletes_core_headers PCH none)
target_link_libraries(athletes_tools PRIVATE PkgConfig::CAIRO GIF::GIF)
athletes_layer(athletes_environments SOURCES ${ATHLETES_ENVIRONMENT_SOURCES} DEPENDS athletes_core_headers VIEW environments PCH shared)
# The MuJoCo models are compiled in (environments/mujoco/assets/*.xml as string constants), so a
# run never depends on where the files were installed; they are installed as well, for viewers.
target_link_libraries(athletes_environments PRIVATE athletes_mujoco PkgConfig::CAIRO)
# OSMesa's header only: the library is opened at the first MuJoCo picture (mujoco_renderer.cpp).
target_include_directories(athletes_environments PRIVATE ${OSMESA_INCLUDE_DIRS})
file(GLOB ATHLETES_MUJOCO_ASSETS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/environments/mujoco/assets/*.xml)
set(ATHLETES_MUJOCO_ASSET_TABLE "")
foreach(asset ${ATHLETES_MUJOCO_ASSETS})
  get_filename_component(asset_name ${asset} NAME)
  file(READ ${asset} asset_text)
  string(APPEND ATHLETES_MUJOCO_ASSET_TABLE "    {\"${asset_name}\", R\"MJCF(${asset_text})MJCF\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${asset})
endforeach()
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/mujoco_assets.cpp @ONLY CONTENT
"// Generated by CMakeLists.txt from environments/mujoco/assets/*.xml: do not edit.
#include \"environments/mujoco/mujoco_model.hpp\"

#include <utility>

namespace athletes::mujoco {
namespace {
const std::pair<const char*, const char*> kAssets[] = {
${ATHLETES_MUJOCO_ASSET_TABLE}};
}  // namespace

std::string_view embedded_asset(std::string_view name) {
  for (const auto& [file, text] : kAssets)
    if (name == file) return text;
  return {};
}

std::vector<std::string> embedded_asset_names() {
  std::vector<std::string> names;
  for (const auto& [file, text] : kAssets) names.emplace_back(file);
  return names;
}

}  // namespace athletes::mujoco
")
target_sources(athletes_environments PRIVATE ${PROJECT_BINARY_DIR}/generated/mujoco_assets.cpp)
set_source_files_properties(${PROJECT_BINARY_DIR}/generated/mujoco_assets.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
athletes_layer(athletes_worlds SOURCES ${ATHLETES_WORLD_SOURCES} DEPENDS athletes_core_headers VIEW worlds PCH shared)
athletes_layer(athletes_algorithms SOURCES ${ATHLETES_ALGORITHM_SOURCES} DEPENDS athletes_core_headers VIEW algorithms PCH shared)

add_library(athletes SHARED $<TARGET_OBJECTS:athletes_config> $<TARGET_OBJECTS:athletes_numerics_host>
  $<TARGET_OBJECTS:athletes_numerics> $<TARGET_OBJECTS:athletes_base> $<TARGET_OBJECTS:athletes_core> $<TARGET_OBJECTS:athletes_tools>
  $<TARGET_OBJECTS:athletes_environments> $<TARGET_OBJECTS:athletes_worlds> $<TARGET_OBJECTS:athletes_algorithms>)
add_library(Athletes::athletes ALIAS athletes)
target_include_directories(athletes PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/athletes/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/athletes/components>)
target_link_libraries(athletes PUBLIC torch yaml-cpp spdlog::spdlog Boost::headers PRIVATE BLAS::BLAS $<BUILD_INTERFACE:athletes_mujoco>
  $<BUILD_INTERFACE:PkgConfig::CAIRO> $<BUILD_INTERFACE:GIF::GIF> ${CMAKE_DL_LIBS})
set_target_properties(athletes PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
# Executables that share the core's precompiled header.
function(athletes_share_pch target)
  # Executables would get -fPIE where the library's PCH was built with -fPIC; GCC then rejects it.
  target_compile_options(${target} PRIVATE -fPIC)
  target_precompile_headers(${target} REUSE_FROM athletes_core)
endfunction()

function(athletes_link_allocator target)  # the allocator, or the sanitizers' run-time options
  if(ATHLETES_SANITIZE OR ATHLETES_FUZZ)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/sanitizers/default_options.cpp)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/cmake/sanitizers/default_options.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  elseif(ATHLETES_USE_JEMALLOC AND JEMALLOC_FOUND)
    # --no-as-needed: nothing calls jemalloc by name, it replaces malloc by being linked first.
    target_link_options(${target} PRIVATE "LINKER:--no-as-needed")
    target_link_libraries(${target} PRIVATE PkgConfig::JEMALLOC)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/jemalloc_config.cpp)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/cmake/jemalloc_config.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  endif()
endfunction()

# ---- the command -----------------------------------------------------------------------------------
file(GLOB ATHLETES_CLI_SOURCES CONFIGURE_DEPENDS athletes/src/cli/*.cpp)
add_executable(athletes-cli ${ATHLETES_CLI_SOURCES})
set_target_properties(athletes-cli PROPERTIES OUTPUT_NAME athletes INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(athletes-cli PRIVATE athletes CLI11::CLI11)
athletes_link_allocator(athletes-cli)  # no precompiled header: one of its files needs torch
# `athletes experiment` under mpirun (Debian's Open MPI); without it experiments run locally only.
set(MPI_CXX_SKIP_MPICXX TRUE)  # the C API only
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  target_link_libraries(athletes-cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(athletes-cli PRIVATE ATHLETES_HAVE_MPI=1)
endif()

# ---- tests, benchmarks -----------------------------------------------------------------------------
if(ATHLETES_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ATHLETES_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ATHLETES_FUZZ)
  add_subdirectory(fuzz)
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
install(FILES ${ATHLETES_MUJOCO_ASSETS} DESTINATION ${CMAKE_INSTALL_DATADIR}/athletes/mujoco)
install(EXPORT AthletesTargets NAMESPACE Athletes:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/AthletesConfig.cmake.in ${PROJECT_BINARY_DIR}/AthletesConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/AthletesConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/AthletesConfig.cmake ${PROJECT_BINARY_DIR}/AthletesConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Athletes)
