// System tests: the final depth buffer of every in-repo scene, read back from
// the memory model through the tile table, equals the brute-force reference
// bit for bit in every depth format; every HiZ decision is checked against
// the exact buffer at the moment of the decision; the error against exact
// depth stays within the bounds docs/NUMERICS.md reports.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "rtl_models/frontend_core.h"
#include "rtl_models/depth_function.h"
#include "rtl_models/scene.h"
#include "testbench/system/reference.h"
#include "tlm/config.h"
#include "tlm/system.h"

using namespace stochz;

namespace {

struct Case {
    const char* scene;
    DepthFormat format;
};

// Largest error of a written sample against exact depth, in LSBs, that the
// fp32 descriptor may cause (measured figures: docs/NUMERICS.md).
double err_bound(DepthFormat f) {
    switch (f) {
        case DepthFormat::Unorm16: return 0.51;  // rounding alone is 0.5
        case DepthFormat::Unorm24: return 8.0;   // measured up to 5.0 (engine)
        default: return 16.0;                    // measured up to 10.6 (engine, complementary)
    }
}

void run_case(const Case& c, std::vector<std::string> sets = {}) {
    Scene scene = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + c.scene + ".json");
    nlohmann::json cfgj = default_config_json();
    sets.push_back(std::string("depth.format=") + format_name(c.format));
    for (auto& s : sets) apply_set(cfgj, s);
    Config cfg = parse_config(cfgj, "test");
    scene = resolve_scene_size(scene, cfg);
    RunOptions opt;
    opt.keep_triangles = true;
    opt.record_decisions = true;
    FrameResult r = run_frame(scene, cfg, cfgj, opt);

    // The front end's output is the reference's input: check it against a direct transform.
    FrontEndStats fs;
    std::vector<ClipTriangle> direct = transform_and_clip_scene(scene, fs);
    ASSERT_EQ(direct.size(), r.triangles.size());

    // Decisions by (triangle, tile).
    std::map<std::pair<uint32_t, uint32_t>, CoarseDecision> dec;
    for (auto& d : r.decisions) dec[{d.triangle_id, d.tile_index}] = d.decision;
    const int tw = int(cfg.raster.tile_width), th = int(cfg.raster.tile_height);
    uint64_t bad_cull = 0, bad_pass = 0, checked = 0, culled_samples = 0;
    std::map<std::pair<uint32_t, uint32_t>, bool> sample_pass;  // (triangle, tile) -> some covered sample passes
    const TileGeometry& geo = r.tile_geometry;
    auto visit = [&](size_t ti, int px, int py, int s, bool pass, const std::vector<uint32_t>&) {
        uint32_t tile = uint32_t(geo.tile_index(px / tw, py / th, geo.group_of(s)));
        auto it = dec.find({uint32_t(ti), tile});
        ++checked;
        if (it == dec.end()) { ++bad_cull; return; }  // the pipeline never saw this covered sample
        if (it->second == CoarseDecision::Cull) {
            ++culled_samples;
            if (pass) ++bad_cull;
        }
        if (it->second == CoarseDecision::Pass && !pass) ++bad_pass;
        bool& p = sample_pass[{uint32_t(ti), tile}];
        p = p || pass;
    };
    DepthGlobals globals = frame_depth_globals(scene, cfg);
    stochz_ref::RefResult ref = stochz_ref::reference_depth(r.triangles, r.width, r.height, r.spp, cfg.scene.seed,
                                                            c.format, visit, &globals,
                                                            cfg.raster.defocus_coefficients == 6);
    ASSERT_EQ(ref.depth.size(), r.depth.size());
    size_t mismatches = 0, first = SIZE_MAX;
    for (size_t i = 0; i < ref.depth.size(); ++i)
        if (ref.depth[i] != r.depth[i]) { if (!mismatches) first = i; ++mismatches; }
    EXPECT_EQ(mismatches, 0u) << "first at sample " << first << " (pixel " << first / r.spp % r.width << ","
                              << first / r.spp / r.width << ")";
    EXPECT_EQ(bad_cull, 0u) << "tiles culled although a covered sample passes";
    if (cfg.hiz.algorithm == "oracle") {
        // Exact: a tile no covered sample passes must have been culled.
        std::map<std::pair<uint32_t, uint32_t>, bool> any_pass;
        for (auto& kv : dec) any_pass[kv.first] = false;
        for (auto& kv : sample_pass) any_pass[kv.first] = any_pass[kv.first] || kv.second;
        for (auto& kv : any_pass)
            if (!kv.second) {
                EXPECT_EQ(dec[kv.first], CoarseDecision::Cull) << "tile " << kv.first.second;
            }
    }
    EXPECT_EQ(bad_pass, 0u) << "tiles passed although a covered sample fails";
    EXPECT_GT(ref.samples_written, 0u);
    // ClearCoatTest is a row of spheres with little occlusion: FORWARD culls nothing there.
    if (cfg.hiz.algorithm != "none" && std::string(c.scene) != "clearcoat" && !scene.has_motion() &&
        !scene.has_defocus()) {
        EXPECT_GT(culled_samples, 0u) << "HiZ culled nothing: checker vacuous";
    }
    if (!scene.has_motion() && !scene.has_defocus()) {
        EXPECT_LE(ref.max_err_lsb, err_bound(c.format));
    }
    // Final coarse buffer bounds the final depth of every tile (ORACLE keeps none).
    if (cfg.hiz.algorithm != "none" && cfg.hiz.algorithm != "oracle")
        for (int py = 0; py < r.height; ++py)
            for (int px = 0; px < r.width; ++px)
                for (int s = 0; s < r.spp; ++s) {
                    uint32_t k = depth_key(c.format, r.depth[(size_t(py) * r.width + px) * r.spp + s]);
                    const CoarseEntry& e = r.coarse[size_t(geo.tile_index(px / tw, py / th, geo.group_of(s)))];
                    ASSERT_LE(e.zmin_key, k);
                    ASSERT_GE(e.zmax_key, k);
                }
    std::printf("[numerics] scene=%s format=%s samples_written=%llu max_err_lsb=%.4f max_eval_err_lsb=%.4f checked=%llu culled_samples=%llu\n",
                c.scene, format_name(c.format), (unsigned long long)ref.samples_written, ref.max_err_lsb,
                ref.max_eval_err_lsb, (unsigned long long)checked, (unsigned long long)culled_samples);
}

}  // namespace

#define REF_TEST(scene, fmt_name, fmt) \
    TEST(SystemReference, scene##_##fmt_name) { run_case({#scene, DepthFormat::fmt}); }

REF_TEST(default, unorm16, Unorm16)
REF_TEST(default, unorm24, Unorm24)
REF_TEST(default, float32, Float32)
REF_TEST(default, float32_complementary, Float32Complementary)
REF_TEST(large_terrain, unorm16, Unorm16)
REF_TEST(large_terrain, unorm24, Unorm24)
REF_TEST(large_terrain, float32, Float32)
REF_TEST(large_terrain, float32_complementary, Float32Complementary)
REF_TEST(engine, unorm16, Unorm16)
REF_TEST(engine, unorm24, Unorm24)
REF_TEST(engine, float32, Float32)
REF_TEST(engine, float32_complementary, Float32Complementary)
REF_TEST(render_states, unorm16, Unorm16)
REF_TEST(render_states, unorm24, Unorm24)
REF_TEST(render_states, float32, Float32)
REF_TEST(render_states, float32_complementary, Float32Complementary)
REF_TEST(clearcoat, unorm16, Unorm16)
REF_TEST(clearcoat, unorm24, Unorm24)
REF_TEST(clearcoat, float32, Float32)
REF_TEST(clearcoat, float32_complementary, Float32Complementary)

// Stochastic scenes: the pipeline (tiles, 5D bounds, HiZ, caches) against the per-sample loop.
REF_TEST(chess_motion, unorm24, Unorm24)
REF_TEST(chess_defocus, float32, Float32)
REF_TEST(chess_motion_defocus, float32_complementary, Float32Complementary)
REF_TEST(camera_motion, unorm16, Unorm16)
TEST(SystemReference, chess_motion_defocus_grid8_descriptors) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"raster.descriptor_origin=grid8", "raster.tile_width=4", "raster.tile_height=4", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, chess_defocus_6_coefficients) { run_case({"chess_defocus", DepthFormat::Unorm24}, {"raster.defocus_coefficients=6"}); }
TEST(SystemReference, chess_motion_defocus_spp16_time_split) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"scene.spp=16", "raster.tile_samples=4", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, chess_defocus_spp16_lens_split_no_hiz) { run_case({"chess_defocus", DepthFormat::Unorm24}, {"scene.spp=16", "raster.tile_samples=4", "raster.tile_split=lens", "hiz.algorithm=none", "scene.width=320", "scene.height=180"}); }

// ZMASK HiZ (Paper IV): every decision conservative, buffer bit-exact.
TEST(SystemReference, default_zmask) { run_case({"default", DepthFormat::Unorm24}, {"hiz.algorithm=zmask"}); }
TEST(SystemReference, render_states_zmask_3_layers) { run_case({"render_states", DepthFormat::Float32Complementary}, {"hiz.algorithm=zmask", "hiz.zmask_layers=3"}); }
TEST(SystemReference, large_terrain_zmask) { run_case({"large_terrain", DepthFormat::Unorm24}, {"hiz.algorithm=zmask"}); }
TEST(SystemReference, engine_zmask_4_layers_64) { run_case({"engine", DepthFormat::Float32}, {"hiz.algorithm=zmask", "hiz.zmask_layers=4", "hiz.zmask_samples=64"}); }
TEST(SystemReference, chess_motion_zmask) { run_case({"chess_motion", DepthFormat::Unorm24}, {"hiz.algorithm=zmask", "scene.width=480", "scene.height=270"}); }

// ORACLE: the exact per-sample coarse test (decisions must be exact, not just conservative).
TEST(SystemReference, default_oracle) { run_case({"default", DepthFormat::Unorm24}, {"hiz.algorithm=oracle"}); }
TEST(SystemReference, render_states_oracle) { run_case({"render_states", DepthFormat::Float32}, {"hiz.algorithm=oracle"}); }
TEST(SystemReference, chess_motion_defocus_oracle) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"hiz.algorithm=oracle", "scene.width=320", "scene.height=180"}); }

// Feedback HiZ: exact zmax from the depth unit, instantly or after a delay.
TEST(SystemReference, default_instant_feedback) { run_case({"default", DepthFormat::Unorm24}, {"hiz.algorithm=instant_feedback"}); }
TEST(SystemReference, render_states_feedback) { run_case({"render_states", DepthFormat::Unorm24}, {"hiz.algorithm=feedback", "hiz.feedback_latency_ns=20"}); }
TEST(SystemReference, render_states_instant_feedback_functional) { run_case({"render_states", DepthFormat::Float32}, {"hiz.algorithm=instant_feedback", "timing.mode=functional"}); }
TEST(SystemReference, large_terrain_feedback) { run_case({"large_terrain", DepthFormat::Float32Complementary}, {"hiz.algorithm=feedback"}); }
TEST(SystemReference, chess_motion_feedback_long_delay) { run_case({"chess_motion", DepthFormat::Unorm24}, {"hiz.algorithm=feedback", "hiz.feedback_latency_ns=5000", "scene.width=480", "scene.height=270"}); }

// Architecture variations still match the reference (and so each other).
TEST(SystemReference, default_spp1_tiles4x4) { run_case({"default", DepthFormat::Unorm24}, {"scene.spp=1", "raster.tile_width=4", "raster.tile_height=4"}); }
TEST(SystemReference, default_spp16_tiles4x4_functional) { run_case({"default", DepthFormat::Float32}, {"scene.spp=16", "raster.tile_width=4", "raster.tile_height=4", "timing.mode=functional"}); }
TEST(SystemReference, default_no_hiz_tiny_caches) { run_case({"default", DepthFormat::Unorm24}, {"hiz.algorithm=none", "cache.depth.size_kb=1", "cache.tile_table.size_kb=1"}); }
TEST(SystemReference, default_spp16_tiles4x4x4_time_split) { run_case({"default", DepthFormat::Unorm24}, {"scene.spp=16", "raster.tile_width=4", "raster.tile_height=4", "raster.tile_samples=4"}); }
TEST(SystemReference, default_spp16_tiles8x8x4_lens_split) { run_case({"default", DepthFormat::Float32}, {"scene.spp=16", "raster.tile_samples=4", "raster.tile_split=lens"}); }
TEST(SystemReference, default_spp4_tiles8x4x1) { run_case({"default", DepthFormat::Unorm16}, {"raster.tile_height=4", "raster.tile_samples=1"}); }
TEST(SystemReference, default_spp2_tiles16x2_seed9) { run_case({"default", DepthFormat::Float32Complementary}, {"scene.spp=2", "raster.tile_width=16", "raster.tile_height=2", "scene.seed=9"}); }

// The compressed depth cache (tlm/codec_unit.h): the buffer read back through
// the tile table and the codec equals the reference, in every placement.
TEST(SystemReference, default_depth_offset_post) { run_case({"default", DepthFormat::Unorm24}, {"codec.name=depth_offset", "codec.placement=post"}); }
TEST(SystemReference, default_depth_offset_pre_tiny_cache) { run_case({"default", DepthFormat::Float32}, {"codec.name=depth_offset", "codec.placement=pre", "cache.depth.size_kb=1", "raster.tile_width=4", "raster.tile_height=4"}); }
TEST(SystemReference, engine_depth_offset_hybrid) { run_case({"engine", DepthFormat::Unorm24}, {"codec.name=depth_offset", "codec.placement=hybrid", "raster.tile_width=4", "raster.tile_height=4", "cache.depth.size_kb=4"}); }
TEST(SystemReference, render_states_combined_pre) { run_case({"render_states", DepthFormat::Unorm24}, {"codec.name=combined", "codec.placement=pre", "scene.spp=1"}); }
TEST(SystemReference, large_terrain_aham11_post) { run_case({"large_terrain", DepthFormat::Unorm24}, {"codec.name=aham11", "codec.placement=post"}); }
TEST(SystemReference, default_anchor_pre_feedback) { run_case({"default", DepthFormat::Float32Complementary}, {"codec.name=anchor", "codec.placement=pre", "hiz.algorithm=instant_feedback"}); }
TEST(SystemReference, default_plane_pre_oracle) { run_case({"default", DepthFormat::Unorm24}, {"codec.name=plane", "codec.placement=pre", "hiz.algorithm=oracle", "scene.spp=1"}); }
TEST(SystemReference, chess_motion_defocus_gpe_pre_16spp) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"codec.name=gpe", "codec.placement=pre", "scene.spp=16", "raster.tile_samples=4", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, chess_motion_defocus_gpe_pre_16x16_local) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"codec.name=gpe", "codec.placement=pre", "raster.tile_width=16", "raster.tile_height=16", "raster.tile_samples=1", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, skinned_far_gpe_post_16x16_local) { run_case({"skinned_far", DepthFormat::Float32}, {"codec.name=gpe", "codec.placement=post", "raster.tile_width=16", "raster.tile_height=16", "raster.tile_samples=1"}); }
TEST(SystemReference, skinned_far_defocus_screen_descriptors) { run_case({"skinned_far_defocus", DepthFormat::Unorm24}, {"raster.descriptor_origin=screen"}); }
TEST(SystemReference, skinned_far_defocus_6_spp16) { run_case({"skinned_far_defocus", DepthFormat::Unorm24}, {"raster.defocus_coefficients=6", "scene.spp=16", "raster.tile_samples=4"}); }
TEST(SystemReference, chess_motion_defocus_gpe_pre_grid8) { run_case({"chess_motion_defocus", DepthFormat::Unorm24}, {"codec.name=gpe", "codec.placement=pre", "raster.descriptor_origin=grid8", "raster.tile_width=4", "raster.tile_height=4", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, chess_motion_aham11_do_post) { run_case({"chess_motion", DepthFormat::Unorm24}, {"codec.name=aham11_do", "codec.placement=post", "scene.width=480", "scene.height=270"}); }
TEST(SystemReference, engine_combined_post_reserved_lines) { run_case({"engine", DepthFormat::Unorm24}, {"codec.name=combined", "codec.placement=post", "raster.tile_width=4", "raster.tile_height=4", "cache.depth.size_kb=8"}); }
TEST(SystemReference, chess_defocus_gpe_post) { run_case({"chess_defocus", DepthFormat::Float32}, {"codec.name=gpe", "codec.placement=post", "scene.width=320", "scene.height=180"}); }
TEST(SystemReference, default_depth_offset_post_oracle) { run_case({"default", DepthFormat::Unorm24}, {"codec.name=depth_offset", "codec.placement=post", "hiz.algorithm=oracle", "cache.depth.size_kb=4"}); }
TEST(SystemReference, render_states_depth_offset_post_instant_feedback) { run_case({"render_states", DepthFormat::Float32}, {"codec.name=depth_offset", "codec.placement=post", "hiz.algorithm=instant_feedback", "cache.depth.size_kb=2"}); }
TEST(SystemReference, render_states_depth_offset_hybrid_oracle) { run_case({"render_states", DepthFormat::Unorm24}, {"codec.name=depth_offset", "codec.placement=hybrid", "hiz.algorithm=oracle", "raster.tile_width=4", "raster.tile_height=4", "cache.depth.size_kb=1"}); }
