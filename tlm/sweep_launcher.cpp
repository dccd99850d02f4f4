#include "tlm/sweep_launcher.h"

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

#include "rtl_models/errors.h"

#ifndef STOCHZ_SWEEP_ROOT
#error "STOCHZ_SWEEP_ROOT (the source tree holding python/ and .venv/) is set by CMakeLists.txt"
#endif

namespace stochz {

int launch_sweep(int argc, char** argv) {
    // The sweep is Python (Dask, pandas, matplotlib); the points it runs are
    // this very binary, so it is told where it is. STOCHZ_PYTHON overrides the
    // interpreter (e.g. another virtual environment with the same packages).
    const std::string root = STOCHZ_SWEEP_ROOT;
    const char* env_py = std::getenv("STOCHZ_PYTHON");
    const std::string py = env_py && *env_py ? env_py : root + "/.venv/bin/python";
    if (::access(py.c_str(), X_OK) != 0)
        throw input_error(py, "", "no Python environment for `stochz sweep` (run scripts/install-deps.sh)");
    char self[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
    self[n] = '\0';
    std::string pypath = root + "/python";
    if (const char* old = std::getenv("PYTHONPATH"); old && *old) pypath += std::string(":") + old;
    ::setenv("PYTHONPATH", pypath.c_str(), 1);
    std::vector<std::string> args = {py, "-m", "stochz_sweep", "--stochz", self};
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    std::vector<char*> cargs;
    for (auto& a : args) cargs.push_back(a.data());
    cargs.push_back(nullptr);
    ::execv(py.c_str(), cargs.data());
    throw std::runtime_error("cannot start " + py + ": " + std::strerror(errno));
}

}  // namespace stochz
