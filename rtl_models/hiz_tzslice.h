// TZSLICE coarse depth (Paper IV §5 "Stochastic motion blur", after
// Akenine-Möller et al. 2007): one 32-bit bound per slice of 4x4 pixels x 1
// sample (w x h x time); slice (bx, by, j) holds the samples of pixels
// [4bx, 4bx+4) x [4by, 4by+4) of the tile with sample index j, i.e. time
// stratum j (SamplePattern::time_stratum). A depth tile of tw x th pixels x n
// samples has (tw/4)(th/4)n slices (16 for 8x8x4: 64 B, 2 bits a sample as
// in the paper).
//   Less representation:    bound = zmax of the slice's stored samples
//   Greater representation: bound = zmin
// The representation bit is the LSB of slice 0's bound: Less stores zmax | 1
// (rounded up), Greater stores zmin & ~1 (rounded down); both keep the bound
// conservative, so the bit costs no storage (docs/HIZ_ZMASK.md).
// Updates follow Paper IV: forward (as FORWARD, per slice) plus instant exact
// feedback of every slice's bound from the depth unit (tzslice_feedback).
#pragma once
#include <cstdint>
#include <vector>

#include "hiz_core.h"
#include "hiz_zmask.h"
#include "render_state.h"

namespace stochz {

struct TzSliceLayout {
    int tile_w = 8, tile_h = 8, n = 4;  // depth tile: pixels and samples a pixel
    int slices() const { return (tile_w / 4) * (tile_h / 4) * n; }
    // Slice of tile sample i (tile order: pixel (i / n) row-major, slot i % n).
    int slice_of(int i) const {
        const int pix = i / n, j = i % n, lx = pix % tile_w, ly = pix / tile_w;
        return ((ly / 4) * (tile_w / 4) + lx / 4) * n + j;
    }
    uint32_t bytes() const { return uint32_t(slices()) * 4; }
};

struct TzSliceEntry {
    ZDirection dir = ZDirection::Less;
    std::vector<uint32_t> bound;  // per slice: zmax (Less) or zmin (Greater)
    static TzSliceEntry cleared(const TzSliceLayout& l, uint32_t clear_key);
};

void tzslice_store(const TzSliceEntry& e, uint8_t* out);  // layout.bytes() bytes
TzSliceEntry tzslice_load(const TzSliceLayout& l, const uint8_t* in);

// Samples of the triangle per slice and whether the slice is covered whole.
struct TzSliceCoverage {
    std::vector<uint16_t> covered;  // per slice
    int per_slice = 16;             // samples a slice
};

// Test against the slices the triangle covers (its covered samples pick the
// slices, so only the time strata its samples hit count). [lo, hi] bounds the
// covered samples (whole-tile, whole-shutter bounds from the rasterizer).
// Cull only if every covered slice culls; never Pass (no near bound is kept),
// except Always.
CoarseDecision tzslice_test(CompareFunc f, const TzSliceEntry& e, const TzSliceCoverage& c, uint32_t lo,
                            uint32_t hi);

// Forward update after a tile that was not culled; switches representation
// first (Less -> Greater: zmin unknown, every bound = 0; Greater -> Less: every
// bound = ~0) when f needs the other one.
void tzslice_forward_update(CompareFunc f, bool depth_write, TzSliceEntry& e, const TzSliceCoverage& c,
                            uint32_t lo, uint32_t hi);

// Exact feedback: keys[i] = stored key of tile sample i right after the
// depth test. Intersects each slice bound with the exact one.
void tzslice_feedback(const TzSliceLayout& l, TzSliceEntry& e, const uint32_t* keys);

// Union interval of the entry ([0, max zmax] or [min zmin, ~0]).
CoarseEntry tzslice_interval(const TzSliceEntry& e);

}  // namespace stochz
