#include "sample_pattern.h"

#include <cmath>
#include <stdexcept>

namespace stochz {

uint64_t mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

SamplePattern::SamplePattern(int spp, uint64_t seed) : spp_(spp), seed_(seed) {
    if (!valid_spp(spp)) throw std::invalid_argument("spp must be 1, 2, 4, 8 or 16");
    sub_x_.resize(spp);
    sub_y_.resize(spp);
    lens_cell_.resize(spp);
    // Lens cells: a multiplicative scramble of the index (odd multiplier, so a
    // permutation) decorrelates lens position from time stratum.
    const int mult = spp == 16 ? 5 : spp >= 4 ? 3 : 1;
    for (int i = 0; i < spp; ++i) lens_cell_[i] = (i * mult) % spp;
    gx_ = spp == 2 ? 2 : spp == 8 ? 4 : spp == 16 ? 4 : spp == 4 ? 2 : 1;
    gy_ = spp / gx_;
    t0_.resize(spp); a0_.resize(spp); b0_.resize(spp);
    tw_ = 1.0 / spp; aw_ = 2.0 / gx_; bw_ = 2.0 / gy_;
    for (int i = 0; i < spp; ++i) {
        t0_[i] = double(time_stratum(i)) / spp;
        a0_[i] = 2.0 * double(lens_cell_[i] % gx_) / gx_ - 1.0;
        b0_[i] = 2.0 * double(lens_cell_[i] / gx_) / gy_ - 1.0;
    }
    if (spp == 1) {  // the pixel centre, as the contract's convention
        sub_x_[0] = sub_y_[0] = kSubpixelScale / 2;
        return;
    }
    // Strata: nx * ny cells; jitter inside each cell (n-rooks shuffle keeps
    // x and y projections distinct as well).
    int nx = spp == 2 ? 2 : spp == 8 ? 4 : spp == 16 ? 4 : 2;
    int ny = spp / nx;
    for (int i = 0; i < spp; ++i) {
        int cx = i % nx, cy = i / nx;
        uint64_t h = mix64(seed * 0x100000001b3ull + uint64_t(i) * 7919u + 17u);
        int cw = kSubpixelScale / nx, ch = kSubpixelScale / ny;
        // Keep one step away from the cell border so no two samples coincide.
        sub_x_[i] = cx * cw + 1 + int(h % uint64_t(cw - 1));
        sub_y_[i] = cy * ch + 1 + int((h >> 20) % uint64_t(ch - 1));
    }
}

SampleTUV SamplePattern::tuv(int px, int py, int i) const {
    uint64_t h = mix64(seed_ ^ mix64((uint64_t(uint32_t(py)) << 32) | uint32_t(px)));
    uint64_t hs = mix64(h + uint64_t(i) * 0x9e37u);
    constexpr double k24 = 1.0 / double(1 << 24);
    SampleTUV s;
    // Jittered inside the sample's time stratum ...
    s.t = float(t0_[i] + double(hs & 0xffffff) * k24 * tw_);
    // ... and inside its lens cell of the square [-1, 1]^2 ...
    double a = a0_[i] + double((hs >> 24) & 0xffffff) * k24 * aw_;
    double b = b0_[i] + double(mix64(hs) & 0xffffff) * k24 * bw_;
    // ... mapped to the unit disk by the elliptical grid map (continuous, keeps
    // the strata as disk regions, two square roots instead of a sine and cosine).
    s.u = float(a * std::sqrt(1.0 - 0.5 * b * b));
    s.v = float(b * std::sqrt(1.0 - 0.5 * a * a));
    return s;
}

}  // namespace stochz
