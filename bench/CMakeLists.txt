# Each bench/*.cpp is a benchmark program that prints a table (run them from build/bin).
file(GLOB ATHLETES_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${ATHLETES_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE athletes)
  athletes_share_pch(${name})
  target_compile_definitions(${name} PRIVATE ATHLETES_BENCH_CONFIGS="${PROJECT_SOURCE_DIR}/configs"
                                               ATHLETES_BENCH_SOURCE="${PROJECT_SOURCE_DIR}")
  athletes_link_allocator(${name})
endforeach()
# env_steps runs a bare mj_step loop beside the MuJoCo environments (the limit of their design).
target_link_libraries(env_steps PRIVATE athletes_mujoco)
# policy_forward times the header `athletes export` writes, generated here from the default
# Pendulum policy by export_default_policy.
set(ATHLETES_GENERATED_POLICY ${CMAKE_CURRENT_BINARY_DIR}/generated/pendulum_v1_policy.hpp)
add_custom_command(OUTPUT ${ATHLETES_GENERATED_POLICY}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -E env OPENBLAS_NUM_THREADS=1 $<TARGET_FILE:export_default_policy> ${ATHLETES_GENERATED_POLICY}
  DEPENDS export_default_policy ${PROJECT_SOURCE_DIR}/configs/ppo/pendulum.yaml
  COMMENT "Exporting the default Pendulum policy for policy_forward")
add_custom_target(default_policy_header DEPENDS ${ATHLETES_GENERATED_POLICY})
add_dependencies(policy_forward default_policy_header)
target_include_directories(policy_forward PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
