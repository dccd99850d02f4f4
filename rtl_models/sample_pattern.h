// The sample set: spp samples a pixel at (x, y, t, u, v).
//
// Screen positions lie on the rasterizer's subpixel grid (1/256 pixel) so
// coverage is exact integer arithmetic. The (x, y) offsets form one stratified
// pattern repeated in every pixel (like MSAA patterns: it keeps coverage cheap
// and tiles regular); t, u, v vary per pixel from a hash of (seed, pixel,
// index) and are stratified over the sample index. The same seed gives the
// same set for every architecture configuration.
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
    // Time in [0, 1] and lens position in [-1, 1]^2 for sample i of pixel (px, py).
    SampleTUV tuv(int px, int py, int i) const;
    static bool valid_spp(int spp) { return spp == 1 || spp == 2 || spp == 4 || spp == 8 || spp == 16; }

private:
    int spp_;
    uint64_t seed_;
    std::vector<int> sub_x_, sub_y_;
};

uint64_t mix64(uint64_t x);  // splitmix64 finaliser

}  // namespace stochz
