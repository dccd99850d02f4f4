// Block testbench of FragmentShader (tlm/fragment_shader.h): tile driver ->
// FragmentShader -> a stand-in depth unit that records what arrives and
// reports a chosen number of passing samples and a done time. Expected
// values are computed by hand from the block's timing rule
//   late Z:  issue (one a cycle) -> lanes busy ceil(samples * shading_cycles / lanes)
//            cycles (first free gap) -> forwarded at the end
//   early Z: forwarded at once; the passing samples booked from ztest_done.
// Clock 1000 MHz (1 ns a cycle), 32 lanes, 8x8 tiles x 4 samples = 256 samples.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "rtl_models/shader_core.h"
#include "testbench/blocks/tb_util.h"
#include "tlm/fragment_shader.h"
#include "tlm/system.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

Config fs_cfg() {
    Config c;
    c.raster.tile_width = 8;
    c.raster.tile_height = 8;
    c.scene.spp = 4;
    c.depth.format = DepthFormat::Unorm24;
    c.timing.mode = "lt";
    c.timing.clock_mhz = 1000.0;
    c.shader.samples_per_cycle = 32;
    c.shader.fifo_depth = 8;
    return c;
}

// The depth unit's side of the link: records every tile (deep copies) and
// answers with samples_passed / ztest_done like DepthUnit does.
struct FakeDepthUnit : sc_module {
    PipeTargetSocket<TileTxn> in{"in"};
    struct Got {
        TileCoverage cov;
        std::vector<uint32_t> words;  // shaded words (empty: none)
        sc_time arrival;
    };
    std::vector<Got> got;
    int passed = 0;
    sc_time test_time = ns(10);
    int spt;
    FakeDepthUnit(sc_module_name n, int samples_per_tile) : sc_module(n), spt(samples_per_tile) {
        in.on_receive([this](TileTxn& t, sc_time& d) {
            Got g;
            g.cov = *t.cov;
            if (t.shaded_words) g.words.assign(t.shaded_words, t.shaded_words + spt);
            g.arrival = sc_time_stamp() + d;
            got.push_back(g);
            t.samples_passed = passed;
            t.ztest_done = g.arrival + test_time;
        });
    }
};

struct Bench : sc_module {
    Config cfg;
    TileGeometry geo;
    SamplePattern pattern;
    std::vector<ShaderState> shaders;
    PipeInitiatorSocket<TileTxn> drive{"drive"};
    FragmentShader fs;
    FakeDepthUnit du;
    std::unique_ptr<Runner> runner;
    TriangleSetup setup;
    TileCoverage cov;
    std::vector<sc_time> accepted;

    Bench(sc_module_name n, const Config& c, std::vector<ShaderState> sh)
        : sc_module(n), cfg(c), geo(make_tile_geometry(c, 16, 16)), pattern(int(c.scene.spp), c.scene.seed),
          shaders(std::move(sh)), fs("fs", cfg, pattern, geo, &shaders), du("du", geo.samples_per_tile()) {
        drive.bind(fs.tiles_in);
        fs.tiles_out.bind(du.in);
        // One triangle over the whole screen: tile (0, 0) fully covered.
        ClipTriangle t = ndc_triangle({-3, -3, 0.25f}, {3, -3, 0.5f}, {0, 3, 0.75f}, RenderState{CullMode::None});
        t.draw = 0;
        if (setup_triangle(t, geo, cfg.depth.format, setup) != SetupResult::Ok) SC_REPORT_FATAL("tb", "setup");
        if (!rasterize_tile(setup, pattern, geo, cfg.depth.format, 0, 0, cov)) SC_REPORT_FATAL("tb", "coverage");
    }
    // Sends `n` tiles of the triangle at time 0 (back to back).
    void send_at_zero(int n) {
        runner = std::make_unique<Runner>("runner", [this, n] {
            for (int i = 0; i < n; ++i) {
                TileTxn t;
                t.setup = &setup;
                t.cov = &cov;
                t.tile_index = 0;
                t.triangle_id = uint32_t(i);
                sc_time d = SC_ZERO_TIME;
                drive.send(t, d);
                accepted.push_back(sc_time_stamp() + d);
            }
        });
    }
    nlohmann::json stats() const {
        nlohmann::json flat;
        fs.report(flat);
        return nest_dotted(flat)["shader"];
    }
};

}  // namespace

// Two late-Z (side effects) tiles of 256 samples, 2 cycles each, 32 lanes:
// 16 cycles a tile. Tile 0 issues at 0, done 16 ns; tile 1 issues at 1 ns but
// the lanes are busy until 16: done 32 ns.
TEST(FragmentShaderTb, LateZTilesShadeEveryCoveredSampleInOrder) {
    ShaderState s;
    s.side_effects = true;
    s.shading_cycles = 2;
    auto b = std::make_unique<Bench>("b", fs_cfg(), std::vector<ShaderState>{s});
    ASSERT_TRUE(b->cov.full);
    ASSERT_EQ(b->cov.covered, 256);
    b->send_at_zero(2);
    sc_start();
    ASSERT_EQ(b->du.got.size(), 2u);
    EXPECT_EQ(b->du.got[0].arrival, ns(16));
    EXPECT_EQ(b->du.got[1].arrival, ns(32));
    EXPECT_EQ(b->accepted[0], SC_ZERO_TIME);  // the FIFO takes both at once
    EXPECT_EQ(b->accepted[1], SC_ZERO_TIME);
    EXPECT_EQ(b->du.got[0].cov.covered, 256);  // side effects change nothing
    EXPECT_TRUE(b->du.got[0].words.empty());
    auto st = b->stats();
    EXPECT_EQ(st["samples_shaded"], 512u);
    EXPECT_EQ(st["samples_shaded_late_z"], 512u);
    EXPECT_EQ(st["samples_shaded_early_z"], 0u);
    EXPECT_EQ(st["tiles_late_z"], 2u);
    EXPECT_EQ(st["tiles_early_z"], 0u);
    EXPECT_EQ(st["lane_cycles"], 32u);
    EXPECT_DOUBLE_EQ(st["busy_ns"].get<double>(), 32.0);
    EXPECT_EQ(b->fs.last_retire(), ns(32));
}

// Early Z: forwarded at once; the depth unit says 100 passed, done 10 ns after
// arrival; 100 samples x 4 cycles / 32 lanes = 12.5 -> 13 cycles from 10 ns.
TEST(FragmentShaderTb, EarlyZShadesOnlyThePassingSamplesAfterTheTest) {
    ShaderState s;
    s.shading_cycles = 4;
    auto b = std::make_unique<Bench>("b", fs_cfg(), std::vector<ShaderState>{s});
    b->du.passed = 100;
    b->send_at_zero(1);
    sc_start();
    ASSERT_EQ(b->du.got.size(), 1u);
    EXPECT_EQ(b->du.got[0].arrival, SC_ZERO_TIME);
    EXPECT_EQ(b->du.got[0].cov.covered, 256);
    auto st = b->stats();
    EXPECT_EQ(st["samples_shaded"], 100u);
    EXPECT_EQ(st["samples_shaded_early_z"], 100u);
    EXPECT_EQ(st["tiles_early_z"], 1u);
    EXPECT_EQ(st["lane_cycles"], 13u);
    EXPECT_DOUBLE_EQ(st["busy_ns"].get<double>(), 13.0);
    EXPECT_EQ(b->fs.last_retire(), ns(23));
}

// discard_rate 1: every sample discarded, nothing reaches the depth unit, but
// all 256 were shaded (8 cycles at 1 cycle a sample).
TEST(FragmentShaderTb, FullyDiscardedTileIsDropped) {
    ShaderState s;
    s.discard_rate = 1.0;
    auto b = std::make_unique<Bench>("b", fs_cfg(), std::vector<ShaderState>{s});
    b->send_at_zero(1);
    sc_start();
    EXPECT_TRUE(b->du.got.empty());
    auto st = b->stats();
    EXPECT_EQ(st["samples_shaded"], 256u);
    EXPECT_EQ(st["samples_discarded"], 256u);
    EXPECT_EQ(st["tiles_all_discarded"], 1u);
    EXPECT_EQ(st["lane_cycles"], 8u);
}

// Discard 0.5 with depth output: the depth unit gets exactly the surviving
// samples (per-sample hash) and their output words.
TEST(FragmentShaderTb, DiscardAndDepthOutputReachTheDepthUnit) {
    ShaderState s;
    s.discard_rate = 0.5;
    s.depth_output = true;
    s.depth_offset = 0.1;
    s.depth_jitter = 0.01;
    auto b = std::make_unique<Bench>("b", fs_cfg(), std::vector<ShaderState>{s});
    b->send_at_zero(1);
    sc_start();
    ASSERT_EQ(b->du.got.size(), 1u);
    const auto& g = b->du.got[0];
    ASSERT_EQ(g.words.size(), 256u);
    int kept = 0;
    for (int idx = 0; idx < 256; ++idx) {
        const int px = (idx / 4) % 8, py = (idx / 4) / 8, i = b->geo.member(0, idx % 4);
        const bool d = shader_discards(s, 0, px, py, i, b->pattern);
        ASSERT_EQ(g.cov.mask.test(idx), !d) << idx;
        if (d) continue;
        ++kept;
        const uint32_t w = triangle_sample_word(b->setup, b->pattern, DepthFormat::Unorm24, px, py, i);
        EXPECT_EQ(g.words[size_t(idx)], shader_depth_output(s, DepthFormat::Unorm24, w, 0, px, py, i));
    }
    EXPECT_EQ(g.cov.covered, kept);
    EXPECT_FALSE(g.cov.full);
    EXPECT_GT(kept, 64);
    EXPECT_LT(kept, 192);
    auto st = b->stats();
    EXPECT_EQ(st["samples_discarded"].get<int>(), 256 - kept);
    EXPECT_EQ(g.arrival, ns(8));  // 256 samples / 32 lanes
}

// Back-pressure: a FIFO of 1 holds the second tile until the first issued.
TEST(FragmentShaderTb, FifoDepthOneBackPressures) {
    Config c = fs_cfg();
    c.shader.fifo_depth = 1;
    ShaderState s;
    s.side_effects = true;
    auto b = std::make_unique<Bench>("b", c, std::vector<ShaderState>{s});
    b->send_at_zero(3);
    sc_start();
    ASSERT_EQ(b->du.got.size(), 3u);
    // 8 cycles a tile; in flight 1: tile k issues when tile k-1 left (8 k ns).
    EXPECT_EQ(b->du.got[0].arrival, ns(8));
    EXPECT_EQ(b->du.got[1].arrival, ns(16));
    EXPECT_EQ(b->du.got[2].arrival, ns(24));
    EXPECT_EQ(b->accepted[0], SC_ZERO_TIME);
    EXPECT_EQ(b->accepted[1], SC_ZERO_TIME);
    EXPECT_GT(b->accepted[2], SC_ZERO_TIME);
}
