#include "hash.h"

#include <cstdio>

namespace stochz {

std::string Fnv1a64::hex() const {
    char buf[32];
    std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
    return buf;
}

}  // namespace stochz
