find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

file(GLOB_RECURSE ATHLETES_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ATHLETES_TEST_SOURCES EXCLUDE REGEX "/data/")
add_executable(athletes_tests ${ATHLETES_TEST_SOURCES})
target_link_libraries(athletes_tests PRIVATE athletes Catch2::Catch2 ${CMAKE_DL_LIBS})
target_include_directories(athletes_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
athletes_share_pch(athletes_tests)
# Tests that need no torch skip the PCH (it costs more to load than they cost to compile).
file(GLOB ATHLETES_LIGHT_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/core/config_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/core/yaml_*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/core/compose_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/core/runtime_*.cpp)
athletes_light_sources(${ATHLETES_LIGHT_TESTS})
target_compile_definitions(athletes_tests PRIVATE
  ATHLETES_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  ATHLETES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ATHLETES_BINARY_DIR="${PROJECT_BINARY_DIR}"
  ATHLETES_CLI="$<TARGET_FILE:athletes-cli>"
  ATHLETES_CMAKE_COMMAND="${CMAKE_COMMAND}")
add_dependencies(athletes_tests athletes-cli)
athletes_link_allocator(athletes_tests)
# Each TEST_CASE becomes a CTest test, run from a scratch folder so runs/ never lands in the tree.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work)
# One BLAS thread: OpenBLAS ignores torch::set_num_threads and would spin on the other core.
catch_discover_tests(athletes_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work
  PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
