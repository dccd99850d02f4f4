#include "depth_test_core.h"

namespace stochz {

DepthTestResult depth_test_tile(const TriangleSetup& s, const TileCoverage& cov,
                                const SamplePattern& pat, const TileGeometry& geo, DepthFormat fmt,
                                bool skip_compare, uint32_t* words, const uint32_t* shaded_words) {
    DepthTestResult r;
    const int spp = geo.n();
    const uint8_t* mem = &geo.members[cov.group * spp];
    const int tx0 = cov.tile_x * geo.tile_w, ty0 = cov.tile_y * geo.tile_h;
    const int n = geo.samples_per_tile();
    const CompareFunc f = s.state.compare;
    for (int wi = 0; wi < (n + 63) / 64; ++wi) {
        uint64_t bits = cov.mask.w[wi];
        while (bits) {
            int b = __builtin_ctzll(bits);
            bits &= bits - 1;
            int idx = wi * 64 + b;
            int pix = idx / spp, i = mem[idx % spp];
            int px = tx0 + pix % geo.tile_w, py = ty0 + pix / geo.tile_w;
            uint32_t w = shaded_words ? shaded_words[idx] : triangle_sample_word(s, pat, fmt, px, py, i);
            ++r.tested;
            bool pass = skip_compare || depth_compare(f, depth_key(fmt, w), depth_key(fmt, words[idx]));
            if (pass) {
                ++r.passed;
                if (s.state.depth_write) {
                    words[idx] = w;
                    ++r.written;
                    r.line_written[idx >> 10] |= uint64_t(1) << ((idx >> 4) & 63);
                }
            }
        }
    }
    return r;
}

}  // namespace stochz
