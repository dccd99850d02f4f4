// The stochz command line (CONTRACT.md): run | presets | validate | --version.
#pragma once

namespace stochz {
int cli_main(int argc, char** argv);
}
