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
    auto unit = [](uint64_t bits) { return double(bits & 0xffffff) / double(1 << 24); };
    SampleTUV s;
    s.t = float((double(time_stratum(i)) + unit(hs)) / double(spp_));
    // Jittered point in the sample's lens cell of the square [0, 1]^2 ...
    int c = lens_cell_[i];
    double a = 2.0 * (double(c % gx_) + unit(hs >> 24)) / double(gx_) - 1.0;
    double b = 2.0 * (double(c / gx_) + unit(hs >> 40)) / double(gy_) - 1.0;
    // ... mapped to the unit disk by Shirley-Chiu's concentric map (keeps strata).
    double r, phi;
    const double q = 0.78539816339744830962;  // pi / 4
    if (a == 0.0 && b == 0.0) { r = 0.0; phi = 0.0; }
    else if (std::abs(a) > std::abs(b)) { r = a; phi = q * (b / a); }
    else { r = b; phi = 2.0 * q - q * (a / b); }
    s.u = float(r * std::cos(phi));
    s.v = float(r * std::sin(phi));
    return s;
}

}  // namespace stochz
