// Where each sample of a tile is (x, y, t, u, v), in the tile order codecs
// use (pixel row-major, then slot; TileGeometry). Function codecs evaluate
// their stored depth functions at these sites; AHAM11 predicts in (x, y, t).
#pragma once
#include "codec.h"
#include "raster_core.h"
#include "sample_pattern.h"

namespace stochz {

// out: geo.samples_per_tile() sites for tile (tx, ty) of sample group g.
// Pixels past the frame edge get sites too (their samples stay cleared).
inline void tile_sample_sites(const SamplePattern& pat, const TileGeometry& geo, int tx, int ty, int g,
                              SampleSite* out) {
    const int n = geo.n();
    int k = 0;
    for (int ly = 0; ly < geo.tile_h; ++ly)
        for (int lx = 0; lx < geo.tile_w; ++lx) {
            const int px = tx * geo.tile_w + lx, py = ty * geo.tile_h + ly;
            for (int slot = 0; slot < n; ++slot, ++k) {
                const int i = geo.member(g, slot);
                SampleTUV q = pat.tuv(px, py, i);
                out[k] = SampleSite{sample_x(pat, px, i), sample_y(pat, py, i), q.t, q.u, q.v};
            }
        }
}

}  // namespace stochz
