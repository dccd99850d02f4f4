// Per-tile sample tables for the stochastic (5D) traversal.
//
// A moving or defocused triangle needs every candidate sample's (t, u, v).
// SamplePattern::tuv() hashes them from (seed, pixel, index) each time it is
// asked; here each tile's samples are computed once per frame and kept, in
// structure-of-arrays form, sorted by a fine time cell (kTimeCells of the
// shutter). A time interval then selects one contiguous run of the table
// (start[c0] .. start[c1]), so a sample outside a triangle's time bounds for
// the tile is never touched. The values are exactly tuv()'s (the same floats),
// so any test made from the table decides as a test made from tuv() does.
//
// The tables live in a direct-mapped cache of whole tiles, sized by a byte
// budget: a frame of 1080p at 16 spp would need ~0.8 GB for all of them, and
// triangles visit tiles with strong locality, so a few thousand resident
// tiles serve almost every lookup.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "raster_core.h"
#include "sample_pattern.h"

namespace stochz {

struct TileSampleTable {
    static constexpr int kTimeCells = 256;
    int key = -1;           // tile index (TileGeometry::tile_index) held, -1 = empty
    int n = 0;              // samples in the tile
    // Sorted by time cell; x, y are tile-local pixel positions (exact in fp32).
    float* x = nullptr;
    float* y = nullptr;
    float* t = nullptr;
    float* u = nullptr;
    float* v = nullptr;
    uint16_t* idx = nullptr;  // the sample's index in the tile's mask (pixel row-major, then slot)
    uint16_t* pos = nullptr;  // inverse: sorted position of mask index k
    uint16_t start[kTimeCells + 1] = {};  // run of time cell c: [start[c], start[c + 1])
    std::unique_ptr<unsigned char[]> storage;
    size_t capacity = 0;

    static int time_cell(float t) {
        int c = int(t * float(kTimeCells));
        return c < 0 ? 0 : c >= kTimeCells ? kTimeCells - 1 : c;
    }
};

class SampleTables {
public:
    // budget_bytes: upper bound on the cache's sample storage (at least 16 tiles are kept).
    SampleTables(const SamplePattern& pat, const TileGeometry& geo, size_t budget_bytes = size_t(64) << 20);
    const TileSampleTable& tile(int tx, int ty, int g);
    // tuv() of sample i of pixel (px, py), read from its tile's table.
    SampleTUV tuv(int px, int py, int i);
    const SamplePattern& pattern() const { return pat_; }
    const TileGeometry& geometry() const { return geo_; }
    uint64_t builds() const { return builds_; }
    uint64_t lookups() const { return lookups_; }
    size_t resident_bytes() const;  // storage allocated so far
    static size_t bytes_per_tile(const TileGeometry& geo);

private:
    void build(TileSampleTable& e, int tx, int ty, int g, int key);
    const SamplePattern& pat_;
    TileGeometry geo_;
    std::vector<TileSampleTable> slots_;
    uint32_t mask_ = 0;
    uint64_t builds_ = 0, lookups_ = 0;
};

}  // namespace stochz
