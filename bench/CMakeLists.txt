# Each bench/*.cpp is a benchmark program that prints a table (run them from build/bin).
file(GLOB ATHLETES_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${ATHLETES_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE athletes)
  athletes_share_pch(${name})
  target_compile_definitions(${name} PRIVATE ATHLETES_BENCH_CONFIGS="${PROJECT_SOURCE_DIR}/configs")
  athletes_link_allocator(${name})
endforeach()
# env_steps runs a bare mj_step loop beside the MuJoCo environments (the limit of their design).
target_link_libraries(env_steps PRIVATE athletes_mujoco)
