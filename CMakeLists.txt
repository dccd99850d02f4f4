cmake_minimum_required(VERSION 3.20)
project(stochz VERSION 0.1.0 LANGUAGES CXX)

# SystemC 2.3.4 on Debian is a C++17 build; C++20 fails to link against it.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(STOCHZ_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(STOCHZ_BUILD_TESTS "Build the GoogleTest suites and benchmarks" ON)

# Depth arithmetic must be bit-identical between the pipeline and the
# reference: no FMA contraction, no fast-math.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
if(STOCHZ_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMC REQUIRED IMPORTED_TARGET systemc)
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# rtl_models/: untimed, bit-accurate cores. Plain C++; never includes SystemC.
file(GLOB STOCHZ_RTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/rtl_models/*.cpp)
add_library(stochz_rtl STATIC ${STOCHZ_RTL_SOURCES})
target_include_directories(stochz_rtl PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(stochz_rtl PUBLIC nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF PkgConfig::STB)

# rtl/: SystemVerilog blocks, Verilated with --sc into sc_modules
# (docs/VERIFICATION.md). Debian's verilator 5 (scripts/install-deps.sh);
# its --sc output builds against the same SystemC, C++17.
find_package(verilator 5 REQUIRED HINTS $ENV{VERILATOR_ROOT} /usr/share/verilator)
set(STOCHZ_VERILATOR_ARGS -Wall -Wno-DECLFILENAME -Wno-UNUSEDSIGNAL)
add_library(stochz_vrtl STATIC)
verilate(stochz_vrtl SYSTEMC PREFIX Vzmask_hiz SOURCES ${CMAKE_SOURCE_DIR}/rtl/zmask_hiz.sv
         VERILATOR_ARGS ${STOCHZ_VERILATOR_ARGS})
target_link_libraries(stochz_vrtl PUBLIC PkgConfig::SYSTEMC)
target_compile_options(stochz_vrtl PRIVATE -w)  # generated code: not ours to warn about

# tlm/: the SystemC modules, the system top and the CLI.
file(GLOB STOCHZ_TLM_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tlm/*.cpp)
list(REMOVE_ITEM STOCHZ_TLM_SOURCES ${CMAKE_SOURCE_DIR}/tlm/main.cpp)
add_library(stochz_tlm STATIC ${STOCHZ_TLM_SOURCES})
target_include_directories(stochz_tlm PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(stochz_tlm PUBLIC SC_INCLUDE_DYNAMIC_PROCESSES
                           STOCHZ_VERSION="${PROJECT_VERSION}")
target_link_libraries(stochz_tlm PUBLIC stochz_rtl stochz_vrtl PkgConfig::SYSTEMC)
# `stochz sweep` runs python/stochz_sweep in the source tree's .venv (docs/SWEEPS.md).
set_source_files_properties(${CMAKE_SOURCE_DIR}/tlm/sweep_launcher.cpp PROPERTIES
                            COMPILE_DEFINITIONS STOCHZ_SWEEP_ROOT="${CMAKE_SOURCE_DIR}")

add_executable(stochz tlm/main.cpp)
target_link_libraries(stochz PRIVATE stochz_tlm)

if(STOCHZ_BUILD_TESTS)
  enable_testing()
  add_subdirectory(testbench)
  add_subdirectory(python)
endif()
