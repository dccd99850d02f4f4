// `stochz sweep ...` hands over to the Python sweep tool (docs/SWEEPS.md).
#pragma once

namespace stochz {
// Replaces this process with python/stochz_sweep run by the interpreter of the
// virtual environment scripts/install-deps.sh makes; returns only by throwing
// (InputError when that environment is missing).
int launch_sweep(int argc, char** argv);
}
