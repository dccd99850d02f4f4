// Entry point of the SystemC test binary: GoogleTest runs inside sc_main, and
// ctest runs one test per process (gtest_discover_tests), so each test
// elaborates exactly once. Our own main() takes precedence over libsystemc's
// and silences the banner before the kernel prints it.
#include <cstdlib>

#include <gtest/gtest.h>
#include <systemc>

int sc_main(int argc, char** argv) {
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer cannot follow SystemC's coroutine stacks and crashes at exit.
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }
#endif

int main(int argc, char** argv) {
    ::setenv("SC_COPYRIGHT_MESSAGE", "DISABLE", 0);
    return sc_core::sc_elab_and_sim(argc, argv);
}
