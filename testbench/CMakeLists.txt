find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of the rtl_models cores: no SystemC in this binary.
file(GLOB UNIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(stochz_unit_tests ${UNIT_SOURCES})
target_link_libraries(stochz_unit_tests PRIVATE stochz_rtl GTest::gtest GTest::gtest_main)
target_compile_definitions(stochz_unit_tests PRIVATE STOCHZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(stochz_unit_tests DISCOVERY_TIMEOUT 60)

# Block testbenches and system tests: SystemC cannot elaborate twice in one
# process, so the binary has its own sc_main running GoogleTest and ctest runs
# every test in its own process (gtest_discover_tests). No gtest_main here:
# libsystemc defines main.
file(GLOB SC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blocks/*.cpp
                                        ${CMAKE_CURRENT_SOURCE_DIR}/system/*.cpp)
add_executable(stochz_sc_tests ${SC_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/sc_gtest_main.cpp)
target_link_libraries(stochz_sc_tests PRIVATE stochz_tlm GTest::gtest)
target_compile_definitions(stochz_sc_tests PRIVATE STOCHZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           STOCHZ_BINARY="$<TARGET_FILE:stochz>")
add_dependencies(stochz_sc_tests stochz)
gtest_discover_tests(stochz_sc_tests DISCOVERY_TIMEOUT 120
                     PROPERTIES ENVIRONMENT "SC_COPYRIGHT_MESSAGE=DISABLE")

# The viewer in a real browser: headless Debian chromium through chromium-driver
# and python3-selenium (scripts/install-deps.sh), Debian's python3 (viewer/test/).
add_test(NAME Viewer.Browser
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/viewer/test/test_viewer_browser.py --stochz $<TARGET_FILE:stochz>)
set_tests_properties(Viewer.Browser PROPERTIES TIMEOUT 300)
# The installed library as a user gets it (docs/LIBRARY.md): cmake --install
# into a fresh prefix, then examples/ configured, built and run out of tree.
add_test(NAME Library.InstalledExamples COMMAND ${CMAKE_SOURCE_DIR}/scripts/test-examples.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Library.InstalledExamples PROPERTIES TIMEOUT 900)

find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(BENCH_SOURCES)
    add_executable(stochz_bench ${BENCH_SOURCES})
    target_link_libraries(stochz_bench PRIVATE stochz_rtl benchmark::benchmark benchmark::benchmark_main)
    target_compile_definitions(stochz_bench PRIVATE STOCHZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endif()
endif()
