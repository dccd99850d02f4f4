# Example 3: two depth pipelines sharing one bus and memory, each frame time
# growing under the other's traffic. Built against an installed stochz:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
cmake_minimum_required(VERSION 3.20)
project(stochz_example_shared_memory LANGUAGES CXX)
find_package(stochz 0.1 REQUIRED)
add_executable(shared_memory main.cpp)
target_link_libraries(shared_memory PRIVATE stochz::tlm)
