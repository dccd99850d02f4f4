#include "sample_pattern.h"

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
    // Per-pixel rotation of the stratum assignment (Cranley-Patterson style).
    int ti = int((uint64_t(i) + (h & 0xff)) % uint64_t(spp_));
    uint64_t hs = mix64(h + uint64_t(i) * 0x9e37u);
    auto unit = [](uint64_t bits) { return float(double(bits & 0xffffff) / double(1 << 24)); };
    SampleTUV s;
    s.t = (float(ti) + unit(hs)) / float(spp_);
    s.u = unit(hs >> 24) * 2.0f - 1.0f;
    s.v = unit(hs >> 40) * 2.0f - 1.0f;
    return s;
}

}  // namespace stochz
