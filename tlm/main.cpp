// stochz entry point. We define main() ourselves (an executable's own main
// takes precedence over the one in libsystemc.so) so the SystemC banner can
// be switched off before the kernel prints it, then enter SystemC as usual.
#include <cstdlib>

#include <systemc>  // declares sc_main with C linkage and sc_elab_and_sim

#include "tlm/cli.h"

int sc_main(int argc, char** argv) { return stochz::cli_main(argc, argv); }

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer cannot follow SystemC's coroutine stacks and crashes at exit.
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }
#endif

int main(int argc, char** argv) {
    ::setenv("SC_COPYRIGHT_MESSAGE", "DISABLE", 0);
    return sc_core::sc_elab_and_sim(argc, argv);
}
