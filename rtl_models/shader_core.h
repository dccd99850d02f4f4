// Fragment shader render state and the depth-test order of thesis §3.2.4 /
// Fig. 13, as pure functions shared by the HiZ unit, the fragment shader
// block and the reference.
//
// The flow (our reading of Fig. 13 and its three properties):
//   early Z (no depth output, no side effects, no discard):
//       HiZ test + update -> per-sample depth test -> shade the passing samples
//   late Z (any of them):
//       HiZ (with the restrictions below) -> shade every covered sample of the
//       tiles HiZ did not cull -> discard / depth output -> per-sample depth test
// What HiZ may still do:
//   depth output  "has no way of knowing what the depth will be ... must
//                 assume that it could be any value": no test on the triangle's
//                 bounds (no cull, no pass); the update uses the whole output
//                 range [key(0), key(1)] instead of them.
//   side effects  "the coarse fail test must be disabled" (the shader must run
//                 even for samples that fail): no cull. Pass stays legal.
//   may discard   "each sample can have either the interpolated depth or ...
//                 retains its previous value": cull and pass stay legal (they
//                 hold for any subset of the covered samples), but no bound may
//                 come from full coverage; the ZMASK update may not move
//                 covered samples into a tighter layer.
#pragma once
#include <cstdint>
#include <vector>

#include "depth_format.h"
#include "hiz_core.h"
#include "hiz_zmask.h"
#include "raster_core.h"
#include "render_state.h"
#include "sample_pattern.h"

namespace stochz {

// Which HiZ actions stay legal for a draw (derived from ShaderState only).
struct HizRules {
    bool early_z = true;            // depth test before the shader
    bool cull_allowed = true;       // coarse fail test
    bool pass_allowed = true;       // coarse pass test (per-sample compare skipped)
    bool triangle_bounds = true;    // the rasterizer's [zmin, zmax] bound the depths written
    bool full_cover_update = true;  // a fully covered tile may set a bound from the triangle
};
HizRules hiz_rules(const ShaderState& s);

// A decision the coarse test reached, made legal: an illegal Cull or Pass
// becomes Ambiguous (the depth unit then decides per sample).
CoarseDecision legal_decision(const HizRules& r, CoarseDecision d);

// What the HiZ test and update see of a tile under the rules: the triangle's
// bounds or, with depth output, the output range of the format; `full` only
// when full coverage may be trusted.
struct HizTileView {
    uint32_t zmin_key, zmax_key;
    bool full;
};
HizTileView hiz_view(const HizRules& r, DepthFormat f, uint32_t tri_zmin, uint32_t tri_zmax, bool full);
// Order keys of the depth range a shader can output ([0, 1] in the format).
CoarseEntry depth_output_range(DepthFormat f);

// ZMASK forward update under the rules. Without discard this is zmask_update.
// With discard a covered sample holds either its old value or the written
// one: Less/LessEqual (Greater/GreaterEqual mirrored) keep every layer and
// lower only the single zmin; Always and NotEqual take the NotEqual update
// ("either the old value or the new one").
void zmask_update_rules(const HizRules& r, CompareFunc f, bool depth_write, ZMaskEntry& e,
                        const ZMaskSamples& covered, uint32_t tri_zmin, uint32_t tri_zmax);

// ---- the shader program's deterministic functions ---------------------------
// Per-sample hash in [0, 2^24) of (draw, pixel, sample index, salt).
uint32_t shader_hash24(uint32_t draw, int px, int py, int sample, uint32_t salt);

// Does the shader discard sample `sample` (pattern index) of pixel (px, py)?
// Discard by rate, or by the alpha mask at the sample position (X, Y in 1/256 px).
bool shader_discards(const ShaderState& s, uint32_t draw, int px, int py, int sample, const SamplePattern& pat);
// The alpha texel a sample reads (for tests): x, y in the mask.
void alpha_texel(const ShaderState& s, uint32_t draw, int64_t X, int64_t Y, int& tx, int& ty);

// Stored word the shader outputs for a sample whose interpolated word is w.
uint32_t shader_depth_output(const ShaderState& s, DepthFormat f, uint32_t w, uint32_t draw, int px, int py,
                             int sample);

// Late-Z shading of one tile: every covered sample is shaded; discarded
// samples leave the coverage; with depth output `words` (samples_per_tile,
// tile order) receives the output word of every surviving sample. `out` is
// the coverage after the shader with covered, full and [zmin, zmax] of the
// survivors (exact, over the words that reach the depth test).
struct ShadeResult {
    int shaded = 0, discarded = 0;
};
ShadeResult shade_tile(const ShaderState& s, const TriangleSetup& setup, const TileCoverage& cov,
                       const SamplePattern& pat, const TileGeometry& geo, DepthFormat f, TileCoverage& out,
                       uint32_t* words);

// Shader lane cycles for n shaded samples (ceil(n * shading_cycles / lanes)).
inline uint64_t shading_cycles(uint64_t samples, uint32_t cycles_per_sample, uint32_t lanes) {
    return (samples * cycles_per_sample + lanes - 1) / lanes;
}

}  // namespace stochz
