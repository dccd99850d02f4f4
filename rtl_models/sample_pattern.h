// The sample set: spp samples a pixel at (x, y, t, u, v).
//
// Screen positions lie on the rasterizer's subpixel grid (1/256 pixel) so
// coverage is exact integer arithmetic. The (x, y) offsets form one stratified
// pattern repeated in every pixel (like MSAA patterns: it keeps coverage cheap
// and tiles regular). t, u, v are jittered per pixel from a hash of (seed,
// pixel, index) inside strata fixed by the sample index:
//   sample s has time stratum time_stratum(s) = s: t in [s/spp, (s+1)/spp);
//   and lens cell lens_cell(s) (a fixed scramble of s) on a gx x gy grid of
//   the lens square, mapped to the unit disk (elliptical grid map).
// Tiles that split a pixel's samples into groups (w x h x n tiles, Paper III
// Fig. 1) group them by time stratum or by lens region; the sample set itself
// never depends on the tile layout. The same seed gives the same set for every
// architecture configuration.
#pragma once
#include <cstdint>
#include <vector>

namespace stochz {

constexpr int kSubpixelBits = 8;
constexpr int kSubpixelScale = 1 << kSubpixelBits;  // 256 steps a pixel

struct SampleTUV { float t, u, v; };

class SamplePattern {
public:
    SamplePattern(int spp, uint64_t seed);
    int spp() const { return spp_; }
    uint64_t seed() const { return seed_; }
    // Offset within the pixel in 1/256 pixel units, in [0, 255].
    int sub_x(int i) const { return sub_x_[i]; }
    int sub_y(int i) const { return sub_y_[i]; }
    // Time in [0, 1] and lens position on the unit disk for sample i of pixel (px, py).
    SampleTUV tuv(int px, int py, int i) const;
    int time_stratum(int i) const { return i; }
    int lens_cell(int i) const { return lens_cell_[i]; }
    int lens_grid_x() const { return gx_; }
    int lens_grid_y() const { return gy_; }
    static bool valid_spp(int spp) { return spp == 1 || spp == 2 || spp == 4 || spp == 8 || spp == 16; }

private:
    int spp_;
    uint64_t seed_;
    std::vector<int> sub_x_, sub_y_, lens_cell_;
    int gx_ = 1, gy_ = 1;
    // Per-index constants of tuv(): stratum origins and sizes (no divisions per sample).
    std::vector<double> t0_, a0_, b0_;
    double tw_ = 1, aw_ = 2, bw_ = 2;
};

uint64_t mix64(uint64_t x);  // splitmix64 finaliser

}  // namespace stochz
