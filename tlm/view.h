// `stochz view OUTDIR [--compare OUTDIR2] [--serve] [--port N]`: turns a
// recorded run (OUT/record.bin, docs/RECORD.md) into OUT/view/index.html, a
// viewer that opens from disk with no server and no network (docs/VIEWER.md).
// The page is the plain JS and canvas of viewer/ (embedded in the binary);
// the data sit beside it in view/data/<run>/ as script files of base64
// columns: a summary loaded at once, and time segments (cache residency) and
// tile blocks (histories) loaded when first needed.
#pragma once
#include <string>

namespace stochz {

struct ViewArgs {
    std::string dir, compare;
    bool serve = false;
    int port = 0;  // --serve: 0 = the first free port from 8000
    bool quiet = false;
};

// Writes DIR/view/ (replacing an earlier one only when complete); returns the
// path of index.html. Bad input (no record, a different tile grid to compare) throws InputError.
std::string write_view(const ViewArgs& a);

// Serves `root` on 127.0.0.1 until the process is stopped (--serve).
void serve_directory(const std::string& root, int port);

}  // namespace stochz
