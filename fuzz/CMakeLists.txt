# libFuzzer targets (clang only): configure a separate build with
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DATHLETES_FUZZ=ON -DATHLETES_BUILD_TESTS=OFF -DATHLETES_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target config_fuzzer
#   build-fuzz/bin/config_fuzzer build-fuzz/fuzz/corpus -max_total_time=600
# It links the config layer alone (no torch), compiled there with -fsanitize=fuzzer-no-link,
# address,undefined: the loader's code is instrumented for coverage and checked by the sanitizers.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ATHLETES_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
add_executable(config_fuzzer config_fuzzer.cpp $<TARGET_OBJECTS:athletes_config>)
target_link_libraries(config_fuzzer PRIVATE athletes_config_headers)
target_compile_options(config_fuzzer PRIVATE -fsanitize=fuzzer)
target_link_options(config_fuzzer PRIVATE -fsanitize=fuzzer)
target_compile_definitions(config_fuzzer PRIVATE ATHLETES_FUZZ_CONFIGS="${PROJECT_SOURCE_DIR}/configs")
# The seed corpus: every file in configs/.
file(GLOB_RECURSE ATHLETES_SEED_CONFIGS ${PROJECT_SOURCE_DIR}/configs/*.yaml)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus)
foreach(f ${ATHLETES_SEED_CONFIGS})
  file(RELATIVE_PATH name ${PROJECT_SOURCE_DIR}/configs ${f})
  string(REPLACE "/" "_" name ${name})
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name} COPYONLY)
endforeach()
athletes_link_allocator(config_fuzzer)  # the sanitizers' run-time defaults
