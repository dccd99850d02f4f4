#include "render_state.h"

namespace stochz {

static const char* kCompareNames[8] = {"never", "less", "equal", "less_equal",
                                       "greater", "not_equal", "greater_equal", "always"};
static const char* kCullNames[3] = {"none", "back", "front"};

bool parse_compare(const std::string& s, CompareFunc& out) {
    for (int i = 0; i < 8; ++i)
        if (s == kCompareNames[i]) { out = CompareFunc(i); return true; }
    return false;
}
bool parse_cull(const std::string& s, CullMode& out) {
    for (int i = 0; i < 3; ++i)
        if (s == kCullNames[i]) { out = CullMode(i); return true; }
    return false;
}
const char* compare_name(CompareFunc c) { return kCompareNames[int(c) & 7]; }
const char* cull_name(CullMode c) { return kCullNames[int(c) % 3]; }

}  // namespace stochz
