# Minimal project consuming an installed flexarm:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=/path/to/flexarm/prefix
#   cmake --build build-embed && ./build-embed/flexarm-embed
cmake_minimum_required(VERSION 3.25)
project(flexarm_embed LANGUAGES CXX)

find_package(flexarm 0.1 REQUIRED)

add_executable(flexarm-embed main.cpp)
# the real-time library only: the blocks and the real-time path, Eigen, no SUNDIALS, yaml-cpp or
# Ceres (a control computer's link; flexarm::flexarm adds the simulation)
target_link_libraries(flexarm-embed PRIVATE flexarm::flexarm_rt)
