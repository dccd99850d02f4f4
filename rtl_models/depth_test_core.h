// Per-sample depth test and write of one tile (the depth unit's datapath).
#pragma once
#include <cstdint>

#include "depth_format.h"
#include "raster_core.h"

namespace stochz {

struct DepthTestResult {
    int tested = 0, passed = 0, written = 0;
    uint64_t line_written[kMaxTileSamples / 16 / 64] = {};  // bit l: a sample of 64-byte line l was written
};

// words: the tile's stored words (samples_per_tile of them, tile order).
// skip_compare: the coarse test proved every covered sample passes.
// shaded_words: the fragment shader's output depth per sample (depth output,
// tile order), or null for the triangle's interpolated depth.
DepthTestResult depth_test_tile(const TriangleSetup& s, const TileCoverage& cov,
                                const SamplePattern& pat, const TileGeometry& geo, DepthFormat fmt,
                                bool skip_compare, uint32_t* words, const uint32_t* shaded_words = nullptr);

}  // namespace stochz
