# A deployed policy, built without libtorch (or any Athletes library): the exported header and
# the torch-free classic-control models (environments/classic/*_dynamics.hpp, pcg64.cpp).
#   cmake -S examples/deploy -B build-deploy -DPOLICY_HEADER=/path/to/cartpole_v1_policy.hpp
#   cmake --build build-deploy && build-deploy/deploy 10 12345
cmake_minimum_required(VERSION 3.16)
project(AthletesDeploy LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(POLICY_HEADER "" CACHE FILEPATH "The header `athletes export` wrote")
if(NOT EXISTS "${POLICY_HEADER}")
  message(FATAL_ERROR "set -DPOLICY_HEADER to the header `athletes export` wrote")
endif()
get_filename_component(policy_name ${POLICY_HEADER} NAME_WE)
set(ATHLETES_SOURCE "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "The Athletes source tree")
add_executable(deploy deploy.cpp ${ATHLETES_SOURCE}/environments/classic/pcg64.cpp)
target_include_directories(deploy PRIVATE ${ATHLETES_SOURCE})
target_compile_definitions(deploy PRIVATE POLICY_HEADER="${POLICY_HEADER}" POLICY=${policy_name})
# The environments' physics is exact only without contraction (as in the main build).
target_compile_options(deploy PRIVATE -ffp-contract=off -Wall -Wextra)
