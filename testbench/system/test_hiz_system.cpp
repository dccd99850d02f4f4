// System tests of the HiZ family added for Paper IV issue 5 (PACKED ZMASK,
// TZSLICE, feedback delay in tiles): on every in-repo scene and the motion
// scenes, every coarse decision the HiZ unit made is replayed against the
// exact buffer at that moment (brute-force reference of reference.h: a cull
// with a passing covered sample, a pass with a failing one, or a covered
// sample the pipeline never saw fails the test), the final coarse buffer
// bounds the final depth of every sample, and depth_buffer.hash equals the
// run with hiz.algorithm=none (the stochz binary, in its own process).
#include <gtest/gtest.h>

#include "testbench/system/hiz_replay.h"

using namespace stochz;
using namespace hiz_replay;

#define HIZ_CASE(name, scene, fmt, ...) \
    TEST(HizSystem, name) { replay({#scene, DepthFormat::fmt, __VA_ARGS__}); }

// PACKED ZMASK on every in-repo scene, several formats, and the motion scenes.
HIZ_CASE(default_packed_zmask, default, Unorm24, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(large_terrain_packed_zmask, large_terrain, Unorm24, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(engine_packed_zmask_float32, engine, Float32, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(render_states_packed_zmask_complementary, render_states, Float32Complementary, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(render_states_packed_zmask_unorm16, render_states, Unorm16, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(clearcoat_packed_zmask, clearcoat, Unorm24, {"hiz.algorithm=packed_zmask"})
HIZ_CASE(chess_motion_packed_zmask, chess_motion, Unorm24, with({"hiz.algorithm=packed_zmask"}, kSmall))
HIZ_CASE(camera_motion_packed_zmask, camera_motion, Unorm16, with({"hiz.algorithm=packed_zmask"}, kSmall))
HIZ_CASE(skinned_motion_packed_zmask, skinned_motion, Float32, with({"hiz.algorithm=packed_zmask"}, kSmall))
HIZ_CASE(spheres_motion_packed_zmask, spheres_motion, Unorm24, with({"hiz.algorithm=packed_zmask"}, kSmall))
HIZ_CASE(chess_motion_defocus_packed_zmask, chess_motion_defocus, Unorm24, with({"hiz.algorithm=packed_zmask"}, kSmall))
// A tiny HiZ cache: every line is evicted and decoded from its packed form over and over.
HIZ_CASE(large_terrain_packed_zmask_1kb_cache, large_terrain, Unorm24, {"hiz.algorithm=packed_zmask", "cache.hiz.size_kb=1", "cache.hiz.ways=0"})
HIZ_CASE(engine_packed_zmask_functional, engine, Unorm24, {"hiz.algorithm=packed_zmask", "timing.mode=functional", "cache.hiz.size_kb=2"})

// TZSLICE on every in-repo scene and the motion scenes.
HIZ_CASE(default_tzslice, default, Unorm24, {"hiz.algorithm=tzslice"})
HIZ_CASE(large_terrain_tzslice, large_terrain, Unorm24, {"hiz.algorithm=tzslice"})
HIZ_CASE(engine_tzslice_float32, engine, Float32, {"hiz.algorithm=tzslice"})
HIZ_CASE(render_states_tzslice_complementary, render_states, Float32Complementary, {"hiz.algorithm=tzslice"})
HIZ_CASE(render_states_tzslice_unorm24, render_states, Unorm24, {"hiz.algorithm=tzslice"})
HIZ_CASE(clearcoat_tzslice, clearcoat, Unorm24, {"hiz.algorithm=tzslice"})
HIZ_CASE(chess_motion_tzslice, chess_motion, Unorm24, with({"hiz.algorithm=tzslice"}, kSmall))
HIZ_CASE(camera_motion_tzslice, camera_motion, Unorm16, with({"hiz.algorithm=tzslice"}, kSmall))
HIZ_CASE(skinned_motion_tzslice, skinned_motion, Float32, with({"hiz.algorithm=tzslice"}, kSmall))
HIZ_CASE(spheres_motion_tzslice, spheres_motion, Unorm24, with({"hiz.algorithm=tzslice"}, kSmall))
HIZ_CASE(chess_motion_defocus_tzslice, chess_motion_defocus, Unorm24, with({"hiz.algorithm=tzslice"}, kSmall))
HIZ_CASE(chess_motion_tzslice_4x4x1, chess_motion, Unorm24,
         with({"hiz.algorithm=tzslice", "raster.tile_width=4", "raster.tile_height=4", "raster.tile_samples=1"}, kSmall))
HIZ_CASE(chess_motion_tzslice_spp16, chess_motion, Unorm24,
         {"hiz.algorithm=tzslice", "scene.spp=16", "raster.tile_samples=4", "scene.width=320", "scene.height=180"})

// ZMASK's greater-than mirror on the mixed-compare scene in the other formats.
HIZ_CASE(render_states_zmask_unorm16, render_states, Unorm16, {"hiz.algorithm=zmask"})

// Feedback with a FIFO delay in tiles (on top of the ns latency).
HIZ_CASE(render_states_feedback_delay_100_tiles, render_states, Unorm24, {"hiz.algorithm=feedback", "hiz.feedback_delay_tiles=100"})
HIZ_CASE(large_terrain_feedback_delay_1000_tiles, large_terrain, Float32, {"hiz.algorithm=feedback", "hiz.feedback_delay_tiles=1000"})
HIZ_CASE(engine_feedback_delay_10_tiles_functional, engine, Unorm24,
         {"hiz.algorithm=feedback", "hiz.feedback_delay_tiles=10", "timing.mode=functional"})

// A delay in tiles holds messages back: fewer applied, no more culls, and
// with a delay longer than the frame nothing is applied (FORWARD's culls).
// (The stochz binary: SystemC elaborates once a process.)
TEST(HizSystem, FeedbackDelayTilesHoldsMessagesBack) {
    auto stats = [](const std::string& sets) {
        std::string out = stochz_test::temp_dir("hiz-delay");
        stochz_test::CliRun r = stochz_test::run_cli(
            "run --quiet --scene " + stochz_test::scene_path("default.json") + " --set timing.mode=functional " + sets +
                " --out " + out, out);
        EXPECT_EQ(r.rc, 0) << r.err;
        std::filesystem::remove_all(out);
        return r.stats;
    };
    nlohmann::json s0 = stats("--set hiz.algorithm=feedback");
    nlohmann::json s1 = stats("--set hiz.algorithm=feedback --set hiz.feedback_delay_tiles=50");
    nlohmann::json sinf = stats("--set hiz.algorithm=feedback --set hiz.feedback_delay_tiles=1000000000");
    nlohmann::json sfwd = stats("--set hiz.algorithm=forward");
    EXPECT_GT(s0["hiz"]["feedback_applied"].get<uint64_t>(), s1["hiz"]["feedback_applied"].get<uint64_t>());
    EXPECT_GT(s1["hiz"]["feedback_pending_at_end"].get<uint64_t>(), 0u);
    EXPECT_GT(s0["hiz"]["culled_16"].get<double>(), sfwd["hiz"]["culled_16"].get<double>());
    EXPECT_EQ(sinf["hiz"]["feedback_applied"].get<uint64_t>(), 0u);
    EXPECT_EQ(sinf["hiz"]["culled_16"].get<double>(), sfwd["hiz"]["culled_16"].get<double>());
    EXPECT_EQ(sinf["depth_buffer"]["hash"], sfwd["depth_buffer"]["hash"]);
}

// Unimplemented combinations of the new keys: exit 2, one line naming the field.
TEST(HizSystem, BadHizConfigNamesTheField) {
    struct Bad { const char* args; const char* field; };
    for (const Bad& b : {Bad{"--set hiz.algorithm=packed_zmask --set hiz.zmask_layers=3", "hiz.zmask_layers"},
                         Bad{"--set hiz.algorithm=packed_zmask --set raster.tile_width=4 --set raster.tile_height=4", "raster.tile_width"},
                         Bad{"--set hiz.algorithm=tzslice --set raster.tile_width=2", "raster.tile_width"},
                         Bad{"--set hiz.algorithm=forward --set hiz.feedback_delay_tiles=10", "hiz.feedback_delay_tiles"},
                         Bad{"--set hiz.algorithm=instant_feedback --set hiz.feedback_delay_tiles=1", "hiz.feedback_delay_tiles"},
                         Bad{"--set hiz.algorithm=feedback --set hiz.feedback_delay_tiles=-1", "hiz.feedback_delay_tiles"}}) {
        std::string out = stochz_test::temp_dir("hiz-bad");
        stochz_test::CliRun r = stochz_test::run_cli(std::string("run --quiet ") + b.args + " --out " + out, out);
        EXPECT_EQ(r.rc, 2) << b.args << ": " << r.err;
        EXPECT_NE(r.err.find(b.field), std::string::npos) << b.args << ": " << r.err;
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
        std::filesystem::remove_all(out);
    }
}

// Coarse-buffer sizes a depth tile (8x8 pixels x 4 samples) and the PACKED
// ZMASK HiZ cache counted in 112 B plain lines.
TEST(HizSystem, CoarseBufferAndPackedCacheSizes) {
    Config cfg;
    cfg.hiz.algorithm = "forward";
    EXPECT_EQ(HizUnit::coarse_bytes_per_tile(cfg), 8u);
    cfg.hiz.algorithm = "zmask";  // 8 ZMASK tiles of 32 samples, 32 B each
    EXPECT_EQ(HizUnit::coarse_bytes_per_tile(cfg), 256u);
    cfg.hiz.algorithm = "tzslice";  // 16 slices x 4 B: 2 bits a sample
    EXPECT_EQ(HizUnit::coarse_bytes_per_tile(cfg), 64u);
    cfg.hiz.algorithm = "packed_zmask";  // 2 PACKED tiles x 16 B: 1 bit a sample
    EXPECT_EQ(HizUnit::coarse_bytes_per_tile(cfg) * 8, uint64_t(8 * 8 * 4));
    for (uint32_t kb : {16u, 8u, 32u, 64u}) {
        cfg.cache.hiz = CacheConfig{kb, 4, 1, 64};
        CacheConfig k = HizUnit::cache_config(cfg);
        const uint64_t lines = uint64_t(k.size_kb) * 1024 / 64;
        EXPECT_EQ(lines % 4, 0u);
        EXPECT_LE(lines * 112, uint64_t(kb) * 1024) << kb << " kB: the plain lines must fit";
        EXPECT_GT((lines + 16) * 112, uint64_t(kb) * 1024) << kb << " kB: at most a kB of 64 B lines short";
    }
    cfg.cache.hiz = CacheConfig{16, 4, 1, 64};
    EXPECT_EQ(HizUnit::cache_config(cfg).size_kb, 9u);  // 144 lines = 15.75 kB of 112 B lines
    cfg.hiz.algorithm = "zmask";
    EXPECT_EQ(HizUnit::cache_config(cfg).size_kb, 16u);
}
