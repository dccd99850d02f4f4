# Example 2: the depth pipeline bound to a memory target written here, whose
# latency the frame time follows. Built against an installed stochz:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
cmake_minimum_required(VERSION 3.20)
project(stochz_example_own_memory LANGUAGES CXX)
find_package(stochz 0.1 REQUIRED)
add_executable(own_memory main.cpp)
target_link_libraries(own_memory PRIVATE stochz::tlm)
