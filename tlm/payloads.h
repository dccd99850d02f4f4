// Payloads on the pipeline links (scene -> front end -> rasterizer -> HiZ ->
// depth unit, and the depth unit's feedback to HiZ). Memory-side links
// carry tlm_generic_payload of one 64-byte line.
#pragma once
#include <cstdint>

#include <systemc>

#include "rtl_models/hiz_core.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/triangle.h"

namespace stochz {

struct TriangleTxn {
    ClipTriangle tri;
    uint32_t id = 0;  // API order across the frame
    // timing.mode=at: when the rasterizer's FIFO took it (set by the rasterizer).
    sc_core::sc_time at_accepted;
};

// A tile of one triangle: its coverage, the triangle's depth function and
// [zmin, zmax] over the covered samples; HiZ adds its coarse decision.
struct TileTxn {
    const TriangleSetup* setup = nullptr;
    const TileCoverage* cov = nullptr;
    uint32_t tile_index = 0;
    uint32_t triangle_id = 0;
    CoarseDecision decision = CoarseDecision::Ambiguous;
    // Fragment shader (late Z): the shader's output depth word of every
    // covered sample (tile order), or null for the interpolated depth.
    const uint32_t* shaded_words = nullptr;
    // The rasterizer's depth word of every covered sample (tile order), when
    // its traversal computed them (hull, LT and functional: the tile is
    // consumed inside the rasterizer's send); null: evaluate them again.
    const uint32_t* raster_words = nullptr;
    // Set by the depth unit on return: samples that passed the depth test and
    // when the tile was done (the early-Z shader shades exactly those).
    int samples_passed = -1;
    sc_core::sc_time ztest_done;
};

struct FeedbackTxn {
    FeedbackMessage msg;
};

}  // namespace stochz
