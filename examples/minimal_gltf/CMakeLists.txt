# Example 1: the smallest sc_main that renders a glTF with stochz's depth
# pipeline on the built-in bus and memory. Built against an installed stochz:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
cmake_minimum_required(VERSION 3.20)
project(stochz_example_minimal_gltf LANGUAGES CXX)
find_package(stochz 0.1 REQUIRED)
add_executable(minimal_gltf main.cpp)
target_link_libraries(minimal_gltf PRIVATE stochz::tlm)
