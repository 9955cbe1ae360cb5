find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

# Two test programs, as the layers split: the config layer's tests need no torch (they link the
# config objects alone and have no precompiled header); everything else shares the core's.
file(GLOB_RECURSE ATHLETES_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ATHLETES_TEST_SOURCES EXCLUDE REGEX "/(data|config)/")
file(GLOB ATHLETES_CONFIG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp)

add_executable(athletes_config_tests ${ATHLETES_CONFIG_TEST_SOURCES} $<TARGET_OBJECTS:athletes_config>)
target_link_libraries(athletes_config_tests PRIVATE athletes_config_headers Catch2::Catch2)
target_include_directories(athletes_config_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

list(REMOVE_ITEM ATHLETES_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_executable(athletes_tests ${ATHLETES_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(athletes_tests PRIVATE athletes Catch2::Catch2 GIF::GIF ${CMAKE_DL_LIBS})  # giflib: render tests decode the GIFs
target_include_directories(athletes_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
athletes_share_pch(athletes_tests)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
foreach(t athletes_tests athletes_config_tests)
  target_compile_definitions(${t} PRIVATE
    ATHLETES_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    ATHLETES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ATHLETES_BINARY_DIR="${PROJECT_BINARY_DIR}"
    ATHLETES_CLI="$<TARGET_FILE:athletes-cli>"
    ATHLETES_CMAKE_COMMAND="${CMAKE_COMMAND}")
endforeach()
add_dependencies(athletes_tests athletes-cli)
athletes_link_allocator(athletes_tests)
athletes_link_allocator(athletes_config_tests)
# Each TEST_CASE becomes a CTest test, run from a scratch folder so runs/ never lands in the tree.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work)
# One BLAS thread: OpenBLAS ignores torch::set_num_threads and would spin on the other core.
catch_discover_tests(athletes_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work
  PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
catch_discover_tests(athletes_config_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work)
