#include "hiz_tzslice.h"

#include <algorithm>
#include <cstring>

namespace stochz {

TzSliceEntry TzSliceEntry::cleared(const TzSliceLayout& l, uint32_t clear_key) {
    TzSliceEntry e;
    e.bound.assign(size_t(l.slices()), clear_key);
    return e;
}

void tzslice_store(const TzSliceEntry& e, uint8_t* out) {
    for (size_t s = 0; s < e.bound.size(); ++s) {
        uint32_t v = e.bound[s];
        if (s == 0) v = e.dir == ZDirection::Less ? (v | 1u) : (v & ~1u);  // the direction bit, conservatively
        std::memcpy(out + 4 * s, &v, 4);
    }
}

TzSliceEntry tzslice_load(const TzSliceLayout& l, const uint8_t* in) {
    TzSliceEntry e;
    e.bound.resize(size_t(l.slices()));
    for (size_t s = 0; s < e.bound.size(); ++s) std::memcpy(&e.bound[s], in + 4 * s, 4);
    e.dir = (e.bound[0] & 1u) ? ZDirection::Less : ZDirection::Greater;
    return e;
}

namespace {

// One slice, Less representation (bound = zmax).
CoarseDecision slice_less(CompareFunc f, uint32_t zmax, uint32_t lo) {
    switch (f) {
        case CompareFunc::Never: return CoarseDecision::Cull;
        case CompareFunc::Less: return lo >= zmax ? CoarseDecision::Cull : CoarseDecision::Ambiguous;
        case CompareFunc::LessEqual:
        case CompareFunc::Equal: return lo > zmax ? CoarseDecision::Cull : CoarseDecision::Ambiguous;
        default: return CoarseDecision::Ambiguous;  // greater family cannot be decided on zmax
    }
}
// Greater representation (bound = zmin).
CoarseDecision slice_greater(CompareFunc f, uint32_t zmin, uint32_t hi) {
    switch (f) {
        case CompareFunc::Never: return CoarseDecision::Cull;
        case CompareFunc::Greater: return hi <= zmin ? CoarseDecision::Cull : CoarseDecision::Ambiguous;
        case CompareFunc::GreaterEqual:
        case CompareFunc::Equal: return hi < zmin ? CoarseDecision::Cull : CoarseDecision::Ambiguous;
        default: return CoarseDecision::Ambiguous;
    }
}

}  // namespace

CoarseDecision tzslice_test(CompareFunc f, const TzSliceEntry& e, const TzSliceCoverage& c, uint32_t lo,
                            uint32_t hi) {
    if (f == CompareFunc::Always) return CoarseDecision::Pass;
    for (size_t s = 0; s < e.bound.size(); ++s) {
        if (!c.covered[s]) continue;
        CoarseDecision d = e.dir == ZDirection::Less ? slice_less(f, e.bound[s], lo) : slice_greater(f, e.bound[s], hi);
        if (d != CoarseDecision::Cull) return CoarseDecision::Ambiguous;
    }
    return CoarseDecision::Cull;  // every covered slice culls (or none is covered)
}

void tzslice_forward_update(CompareFunc f, bool depth_write, TzSliceEntry& e, const TzSliceCoverage& c,
                            uint32_t lo, uint32_t hi) {
    if (!depth_write || f == CompareFunc::Never || f == CompareFunc::Equal) return;
    const ZDirection want = wanted_direction(f, e.dir);
    if (want != e.dir) {
        // Only one kind of bound is kept: the other is unknown after a switch.
        e.dir = want;
        std::fill(e.bound.begin(), e.bound.end(), want == ZDirection::Less ? UINT32_MAX : 0u);
    }
    const bool less = e.dir == ZDirection::Less;
    for (size_t s = 0; s < e.bound.size(); ++s) {
        if (!c.covered[s]) continue;
        const bool full = c.covered[s] == c.per_slice;
        uint32_t& b = e.bound[s];
        switch (f) {
            case CompareFunc::Less:
            case CompareFunc::LessEqual:  // Less representation: every covered sample ends <= hi
                if (full) b = std::min(b, hi);
                break;
            case CompareFunc::Greater:
            case CompareFunc::GreaterEqual:  // Greater representation: every covered sample ends >= lo
                if (full) b = std::max(b, lo);
                break;
            case CompareFunc::Always:
                if (full) b = less ? hi : lo;
                else b = less ? std::max(b, hi) : std::min(b, lo);
                break;
            default:  // NotEqual: the old value or the new one
                b = less ? std::max(b, hi) : std::min(b, lo);
                break;
        }
    }
}

void tzslice_feedback(const TzSliceLayout& l, TzSliceEntry& e, const uint32_t* keys) {
    const bool less = e.dir == ZDirection::Less;
    std::vector<uint32_t> exact(e.bound.size(), less ? 0u : UINT32_MAX);
    const int spt = l.tile_w * l.tile_h * l.n;
    for (int i = 0; i < spt; ++i) {
        uint32_t& x = exact[size_t(l.slice_of(i))];
        x = less ? std::max(x, keys[i]) : std::min(x, keys[i]);
    }
    for (size_t s = 0; s < e.bound.size(); ++s)
        e.bound[s] = less ? std::min(e.bound[s], exact[s]) : std::max(e.bound[s], exact[s]);
}

CoarseEntry tzslice_interval(const TzSliceEntry& e) {
    CoarseEntry t = e.dir == ZDirection::Less ? CoarseEntry{0, 0} : CoarseEntry{UINT32_MAX, UINT32_MAX};
    for (uint32_t b : e.bound) {
        if (e.dir == ZDirection::Less) t.zmax_key = std::max(t.zmax_key, b);
        else t.zmin_key = std::min(t.zmin_key, b);
    }
    return t;
}

}  // namespace stochz
