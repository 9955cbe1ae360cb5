# Each bench/*.cpp is a benchmark program that prints a table (run them from build/bin).
file(GLOB ATHLETES_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${ATHLETES_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE athletes)
  athletes_share_pch(${name})
  athletes_link_allocator(${name})
endforeach()
