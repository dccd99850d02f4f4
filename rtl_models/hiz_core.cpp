#include "hiz_core.h"

#include <algorithm>

namespace stochz {

const char* decision_name(CoarseDecision d) {
    switch (d) {
        case CoarseDecision::Pass: return "pass";
        case CoarseDecision::Cull: return "cull";
        default: return "ambiguous";
    }
}

CoarseDecision coarse_test(CompareFunc f, const CoarseEntry& t, uint32_t lo, uint32_t hi) {
    switch (f) {
        case CompareFunc::Never: return CoarseDecision::Cull;
        case CompareFunc::Always: return CoarseDecision::Pass;
        case CompareFunc::Less:
            if (lo >= t.zmax_key) return CoarseDecision::Cull;
            if (hi < t.zmin_key) return CoarseDecision::Pass;
            return CoarseDecision::Ambiguous;
        case CompareFunc::LessEqual:
            if (lo > t.zmax_key) return CoarseDecision::Cull;
            if (hi <= t.zmin_key) return CoarseDecision::Pass;
            return CoarseDecision::Ambiguous;
        case CompareFunc::Greater:
            if (hi <= t.zmin_key) return CoarseDecision::Cull;
            if (lo > t.zmax_key) return CoarseDecision::Pass;
            return CoarseDecision::Ambiguous;
        case CompareFunc::GreaterEqual:
            if (hi < t.zmin_key) return CoarseDecision::Cull;
            if (lo >= t.zmax_key) return CoarseDecision::Pass;
            return CoarseDecision::Ambiguous;
        case CompareFunc::Equal:
            if (hi < t.zmin_key || lo > t.zmax_key) return CoarseDecision::Cull;
            return CoarseDecision::Ambiguous;
        case CompareFunc::NotEqual:
            if (lo == hi && t.zmin_key == t.zmax_key && lo == t.zmin_key) return CoarseDecision::Cull;
            return CoarseDecision::Ambiguous;
    }
    return CoarseDecision::Ambiguous;
}

void forward_update(CompareFunc f, bool depth_write, CoarseEntry& t, uint32_t lo, uint32_t hi,
                    bool full) {
    if (!depth_write) return;
    switch (f) {
        case CompareFunc::Never:
        case CompareFunc::Equal:  // a passing sample rewrites its own value
            return;
        case CompareFunc::Less:
        case CompareFunc::LessEqual:
            // Every written value is >= lo; after a full cover every sample is <= hi.
            t.zmin_key = std::min(t.zmin_key, lo);
            if (full) t.zmax_key = std::min(t.zmax_key, hi);
            return;
        case CompareFunc::Greater:
        case CompareFunc::GreaterEqual:
            t.zmax_key = std::max(t.zmax_key, hi);
            if (full) t.zmin_key = std::max(t.zmin_key, lo);
            return;
        case CompareFunc::Always:
            if (full) { t.zmin_key = lo; t.zmax_key = hi; return; }
            [[fallthrough]];
        case CompareFunc::NotEqual:
            t.zmin_key = std::min(t.zmin_key, lo);
            t.zmax_key = std::max(t.zmax_key, hi);
            return;
    }
}

}  // namespace stochz
