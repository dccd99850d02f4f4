// Rasterizer core: triangle setup on the 1/256 subpixel grid, integer edge
// functions with the top-left fill rule, per-tile coverage masks and the
// triangle's conservative [zmin, zmax] per tile.
#pragma once
#include <cstdint>
#include <vector>

#include "depth_format.h"
#include "depth_function.h"
#include "depth_plane.h"
#include "render_state.h"
#include "sample_pattern.h"
#include "stochastic_bounds.h"
#include "triangle.h"

namespace stochz {

class SampleTables;

constexpr int kMaxTileSamples = 4096;

enum class TileSplit : uint8_t { Time = 0, Lens = 1 };

// A tile is tile_w x tile_h pixels x n samples (Paper III Fig. 1). With
// n = spp (the default) a tile holds all of its pixels' samples; with n < spp
// a pixel's samples are split into spp / n groups by time stratum or by lens
// region, each group a tile of its own. Inside a tile, samples are ordered
// pixel row-major, then slot (member(g, slot) is the sample index). Tile
// index = (g * tiles_y + ty) * tiles_x + tx.
struct TileGeometry {
    int width = 0, height = 0;   // frame, pixels
    int tile_w = 8, tile_h = 8;  // pixels
    int spp = 4;
    int tile_samples = 0;        // n; 0 = spp
    TileSplit split = TileSplit::Time;
    uint8_t members[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};  // group-major
    uint8_t position[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};  // inverse

    int n() const { return tile_samples ? tile_samples : spp; }
    int groups() const { return spp / n(); }
    int tiles_x() const { return (width + tile_w - 1) / tile_w; }
    int tiles_y() const { return (height + tile_h - 1) / tile_h; }
    int screen_tiles() const { return tiles_x() * tiles_y(); }
    int tile_count() const { return screen_tiles() * groups(); }
    int samples_per_tile() const { return tile_w * tile_h * n(); }
    int tile_bytes() const { return samples_per_tile() * 4; }
    int tile_index(int tx, int ty, int g) const { return (g * tiles_y() + ty) * tiles_x() + tx; }
    int member(int g, int slot) const { return members[g * n() + slot]; }
    int group_of(int s) const { return position[s] / n(); }
    int slot_of(int s) const { return position[s] % n(); }
    // Fills members/position from the pattern's strata (identity when n = spp).
    void init_groups(const SamplePattern& pat);
};

enum class SetupResult { Ok, Degenerate, Culled, OutsideScreen, NotStatic };

struct TriangleSetup {
    int64_t a[3], b[3], c[3];     // E_k(X, Y) = a X + b Y + c >= 0 inside (fill rule folded into c)
    int px0, py0, px1, py1;       // inclusive pixel bounding box, clipped to the screen
    DepthPlane plane;
    RenderState state;
    bool front_facing;
    uint32_t draw;
    // Moving or defocused triangles (the 5D path): coverage per sample at its
    // (t, u, v) in double from the vertices, depth from the fp32 descriptor.
    bool stochastic = false;
    static constexpr int kTimeBuckets = 16;
    float bucket_box[kTimeBuckets][4];  // screen bounds (x0, y0, x1, y1) over t in bucket k (all lens positions)
    DepthFunction fn;  // Paper III's screen form (Grid8 re-bases it; Local uses its kind)
    HomogeneousTriangle hom;
    const DepthGlobals* globals = nullptr;
    // raster.traversal=hull (tables set): the per-tile sample tables, the
    // triangle's time bins, and magnitude bounds of its pixel-homogeneous
    // vertices (x, y, w over the shutter and lens) for the fp32 test's margin.
    // Static triangles use the tables' presence only to take the
    // hierarchical (whole-tile accept/reject) integer traversal.
    SampleTables* tables = nullptr;
    StochasticBounds bounds;
    double vertex_bound[3] = {0, 0, 0};

    // The descriptor the samples of pixel (px, py) are evaluated with: fn
    // (DescriptorOrigin::Screen), or that of the pixel's 8x8 block (Grid8,
    // Local), which depends on the triangle and the block only. Computed on
    // first use and cached, four blocks at a time (a 16x16 tile's), so the
    // order in which samples are evaluated never changes a value.
    const DepthFunction& block_function(int px, int py) const {
        const DescriptorOrigin o = globals->origin;
        // Grid8 leaves the raw motion+defocus form alone: it evaluates around the sample already.
        if (o == DescriptorOrigin::Screen || (o == DescriptorOrigin::Grid8 && fn.kind == DepthFunctionKind::MotionDefocus))
            return fn;
        const int bx = px & ~(kDescriptorBlock - 1), by = py & ~(kDescriptorBlock - 1);
        const int slot = ((by / kDescriptorBlock) & 1) * 2 + ((bx / kDescriptorBlock) & 1);
        if (block_x_[slot] != bx || block_y_[slot] != by) fill_block(slot, bx, by);
        return blocks_[slot];
    }

    // v of the descriptor at sample position (x, y), time t, lens (u, v) of pixel (px, py).
    float eval_depth(int px, int py, float x, float y, float t, float u, float v) const {
        return block_function(px, py).eval(x, y, t, u, v, *globals);
    }

    // Forgets the cached block descriptors (setup of a new triangle).
    void reset_blocks() const {
        for (int i = 0; i < 4; ++i) block_x_[i] = block_y_[i] = -1;
        windows_ready_ = false;
    }

private:
    void fill_block(int slot, int bx, int by) const;
    mutable DepthFunction blocks_[4];
    mutable int block_x_[4] = {-1, -1, -1, -1}, block_y_[4] = {-1, -1, -1, -1};
    mutable DepthWindows windows_;  // Local: the triangle's time windows (on first use)
    mutable bool windows_ready_ = false;
};

// Setup of a triangle. Static triangles take the exact integer path; others
// need the frame's depth globals (nullptr: NotStatic). Returns Ok with `out`
// filled, or why it produces no samples. defocus6: the 6-coefficient
// defocus descriptor instead of the 8-coefficient one. tables: take the
// bounded traversal (raster.traversal=hull) with these per-tile sample
// tables; nullptr: today's brute traversal (raster.traversal=brute), the
// reference. Both give the same coverage, bit for bit.
SetupResult setup_triangle(const ClipTriangle& tri, const TileGeometry& geo, DepthFormat fmt,
                           TriangleSetup& out, const DepthGlobals* globals = nullptr, bool defocus6 = false,
                           SampleTables* tables = nullptr);

struct SampleMask {
    uint64_t w[kMaxTileSamples / 64];
    void clear(int n) { for (int i = 0; i < (n + 63) / 64; ++i) w[i] = 0; }
    bool test(int i) const { return (w[i >> 6] >> (i & 63)) & 1u; }
    void set(int i) { w[i >> 6] |= uint64_t(1) << (i & 63); }
};

struct TileCoverage {
    int tile_x = 0, tile_y = 0, group = 0;
    int covered = 0;                 // samples covered
    int tested = 0;                  // samples whose coverage was evaluated (brute: the bbox part of the tile;
                                     // hull: the samples inside the bounds, each given the full test)
    int bound_checks = 0;            // hull, 5D: samples checked against a time bin's polygon
    int fallbacks = 0;               // hull, 5D: samples the fp32 test left to the double-precision one
    bool full = false;               // every sample of the tile covered
    SampleMask mask;
    uint32_t zmin_key = 0, zmax_key = 0;  // exact bounds of the covered samples' order keys
    // Optional, set by the caller: a buffer of samples_per_tile() words. The
    // hull traversal stores each covered sample's depth word there (tile
    // order) and sets has_words, so the depth test need not evaluate it again.
    uint32_t* words = nullptr;
    bool has_words = false;
};

// Coverage of one tile (sample group g). Returns false if no sample is covered.
bool rasterize_tile(const TriangleSetup& s, const SamplePattern& pat, const TileGeometry& geo,
                    DepthFormat fmt, int tile_x, int tile_y, TileCoverage& out, int group = 0);

// Sample position in pixels (float, exact) of sample i in pixel (px, py).
inline float sample_x(const SamplePattern& pat, int px, int i) {
    return float(px) + float(pat.sub_x(i)) * (1.0f / kSubpixelScale);
}
inline float sample_y(const SamplePattern& pat, int py, int i) {
    return float(py) + float(pat.sub_y(i)) * (1.0f / kSubpixelScale);
}

// Stored word of the triangle's depth at sample i of pixel (px, py).
inline uint32_t sample_depth_word(const DepthPlane& p, const SamplePattern& pat, DepthFormat fmt,
                                  int px, int py, int i) {
    return encode_depth(fmt, p.eval(sample_x(pat, px, i), sample_y(pat, py, i)));
}

// pat.tuv(px, py, i), read from the tile's sample table (the same values).
SampleTUV tables_tuv(SampleTables& tables, int px, int py, int i);

// Either path: the static plane, or the descriptor at the sample's (t, u, v).
inline uint32_t triangle_sample_word(const TriangleSetup& s, const SamplePattern& pat, DepthFormat fmt,
                                     int px, int py, int i) {
    if (!s.stochastic) return sample_depth_word(s.plane, pat, fmt, px, py, i);
    SampleTUV q = s.tables ? tables_tuv(*s.tables, px, py, i) : pat.tuv(px, py, i);
    return encode_depth(fmt, s.eval_depth(px, py, sample_x(pat, px, i), sample_y(pat, py, i), q.t, q.u, q.v));
}

// 5D coverage test of one sample (double precision, from the vertices):
// inside, facing allowed by the cull mode, and depth inside [0, 1] (the
// moving triangle is not clipped; this is its near/far clip). On success
// returns true with the stored word in `word`.
bool stochastic_sample(const TriangleSetup& s, const SamplePattern& pat, DepthFormat fmt, int px, int py, int i,
                       uint32_t& word);

}  // namespace stochz
