# An out-of-tree Athletes plugin: builds libsimple_ppo.so against an installed Athletes.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<athletes install prefix> && cmake --build build
#   athletes --plugin build/libsimple_ppo.so list Agent
cmake_minimum_required(VERSION 3.25)
project(SimplePPOPlugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Athletes REQUIRED CONFIG)
add_library(simple_ppo MODULE simple_ppo.cpp)
target_link_libraries(simple_ppo PRIVATE Athletes::athletes)
