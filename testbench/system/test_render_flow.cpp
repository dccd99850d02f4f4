// System tests of the fragment shader render state (thesis §3.2.4, Fig. 13)
// on scenes/foliage.json and scenes/render_flow.json:
//  - the depth buffer equals the brute-force reference (which discards and
//    outputs depth per sample exactly where the API puts the shader) bit for
//    bit at spp 1/4/16 under HiZ none/forward/zmask;
//  - every coarse decision is conservative against the reference's per-sample
//    result at the moment of the decision, and the final coarse buffer bounds
//    the final depth; no Cull/Pass for depth-output draws, no Cull for
//    side-effect draws;
//  - the shader's sample counts equal the reference's definition (early Z:
//    samples passing the test; late Z: every covered sample, exactly so when
//    HiZ may not cull);
//  - depth_buffer.hash does not depend on hiz.algorithm, caches or timing;
//  - late Z shades more than early Z for the same draw;
//  - a discard-capable draw that covers whole tiles never lowers zmax from
//    that coverage;
//  - bad JSON for the new state keys exits 2 naming the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "rtl_models/scene.h"
#include "testbench/system/cli_util.h"
#include "testbench/system/reference.h"
#include "tlm/config.h"
#include "tlm/system.h"

using namespace stochz;

namespace {

struct FrameRun {
    Scene scene;
    Config cfg;
    FrameResult r;
};

FrameRun run_scene(Scene scene, std::vector<std::string> sets) {
    nlohmann::json cfgj = default_config_json();
    for (auto& s : sets) apply_set(cfgj, s);
    FrameRun out;
    out.cfg = parse_config(cfgj, "test");
    out.scene = resolve_scene_size(std::move(scene), out.cfg);
    RunOptions opt;
    opt.keep_triangles = true;
    opt.record_decisions = true;
    out.r = run_frame(out.scene, out.cfg, cfgj, opt);
    return out;
}

Scene load(const std::string& name) {
    return load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + name + ".json");
}

uint64_t stat(const FrameResult& r, const char* group, const char* key) {
    return r.stats[group][key].get<uint64_t>();
}

// The whole check of one configuration; returns the depth hash.
std::string check_scene(Scene scene, std::vector<std::string> sets) {
    const std::string scene_name = scene.name;
    FrameRun run = run_scene(std::move(scene), sets);
    const FrameResult& r = run.r;
    const Config& cfg = run.cfg;
    const DepthFormat fmt = cfg.depth.format;
    const std::vector<ShaderState> shaders = run.scene.shader_states();

    std::map<std::pair<uint32_t, uint32_t>, CoarseDecision> dec;
    for (auto& d : r.decisions) {
        dec[{d.triangle_id, d.tile_index}] = d.decision;
        const ShaderState& sh = shaders[r.triangles[d.triangle_id].draw];
        if (sh.depth_output) {
            EXPECT_EQ(d.decision, CoarseDecision::Ambiguous) << "depth output: no coarse test";
        }
        if (sh.side_effects) {
            EXPECT_NE(d.decision, CoarseDecision::Cull) << "side effects: no coarse cull";
        }
    }
    const TileGeometry& geo = r.tile_geometry;
    const int tw = geo.tile_w, th = geo.tile_h;
    uint64_t bad_cull = 0, bad_pass = 0, culled = 0;
    auto visit = [&](size_t ti, int px, int py, int s, bool pass, const std::vector<uint32_t>&) {
        auto it = dec.find({uint32_t(ti), uint32_t(geo.tile_index(px / tw, py / th, geo.group_of(s)))});
        if (it == dec.end()) { ++bad_cull; return; }
        if (it->second == CoarseDecision::Cull) { ++culled; if (pass) ++bad_cull; }
        if (it->second == CoarseDecision::Pass && !pass) ++bad_pass;
    };
    DepthGlobals globals = frame_depth_globals(run.scene, cfg);
    stochz_ref::RefResult ref = stochz_ref::reference_depth(r.triangles, r.width, r.height, r.spp, cfg.scene.seed,
                                                            fmt, visit, &globals, false, &shaders);
    size_t mismatches = 0, first = SIZE_MAX;
    for (size_t i = 0; i < ref.depth.size(); ++i)
        if (ref.depth[i] != r.depth[i]) { if (!mismatches) first = i; ++mismatches; }
    EXPECT_EQ(mismatches, 0u) << "first at sample " << first;
    EXPECT_EQ(bad_cull, 0u);
    EXPECT_EQ(bad_pass, 0u);
    EXPECT_GT(ref.discarded, 0u);
    EXPECT_GT(ref.covered_late_z, 0u);
    if (cfg.hiz.algorithm != "none" && cfg.hiz.algorithm != "oracle") {
        if (!run.scene.has_motion() && !run.scene.has_defocus()) {  // FORWARD culls ~nothing under blur
            EXPECT_GT(culled, 0u) << "HiZ culled nothing: checker vacuous";
        }
        uint64_t outside = 0;  // final depth outside the final coarse bounds of its tile
        for (int py = 0; py < r.height; ++py)
            for (int px = 0; px < r.width; ++px)
                for (int s = 0; s < r.spp; ++s) {
                    uint32_t k = depth_key(fmt, r.depth[(size_t(py) * r.width + px) * r.spp + s]);
                    const CoarseEntry& e = r.coarse[size_t(geo.tile_index(px / tw, py / th, geo.group_of(s)))];
                    if (k < e.zmin_key || k > e.zmax_key) ++outside;
                }
        EXPECT_EQ(outside, 0u);
    }
    // Shading work against the API's definition.
    EXPECT_EQ(stat(r, "shader", "samples_shaded_early_z"), ref.shaded_early_z);
    if (cfg.hiz.algorithm == "none") {
        EXPECT_EQ(stat(r, "shader", "samples_shaded_late_z"), ref.covered_late_z);
        EXPECT_EQ(stat(r, "shader", "samples_discarded"), ref.discarded);
    } else {  // HiZ may cull tiles of discarding draws before they are shaded
        EXPECT_LE(stat(r, "shader", "samples_shaded_late_z"), ref.covered_late_z);
        EXPECT_LE(stat(r, "shader", "samples_discarded"), ref.discarded);
    }
    EXPECT_EQ(stat(r, "shader", "samples_shaded"),
              stat(r, "shader", "samples_shaded_early_z") + stat(r, "shader", "samples_shaded_late_z"));
    EXPECT_GT(stat(r, "shader", "tiles_late_z"), 0u);
    EXPECT_GT(stat(r, "shader", "tiles_early_z"), 0u);
    if (cfg.timed()) {
        EXPECT_GT(r.stats["shader"]["busy_ns"].get<double>(), 0.0);
    }
    std::printf("[render_flow] %s %s spp=%d: shaded=%llu (early %llu, late %llu) discarded=%llu culled_samples=%llu\n",
                scene_name.c_str(), cfg.hiz.algorithm.c_str(), r.spp,
                (unsigned long long)stat(r, "shader", "samples_shaded"),
                (unsigned long long)stat(r, "shader", "samples_shaded_early_z"),
                (unsigned long long)stat(r, "shader", "samples_shaded_late_z"),
                (unsigned long long)stat(r, "shader", "samples_discarded"), (unsigned long long)culled);
    return r.hash;
}

std::string check(const std::string& scene_name, std::vector<std::string> sets) {
    return check_scene(load(scene_name), std::move(sets));
}

// chess_motion_defocus (moving, defocused pieces: the 5D path) with shader
// state on some pieces: discard, alpha, depth output, side effects.
Scene stochastic_with_shaders() {
    Scene s = load("chess_motion_defocus");
    auto mask = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/foliage.json").draws.back().shader.alpha;
    for (size_t i = 1; i < s.draws.size(); ++i) {
        ShaderState& sh = s.draws[i].shader;
        switch (i % 5) {
            case 0: sh.discard_rate = 0.3; break;
            case 1: sh.alpha = mask; break;
            case 2: sh.depth_output = true; sh.depth_offset = 0.001; sh.depth_jitter = 0.002; break;
            case 3: sh.side_effects = true; break;
            default: break;  // plain
        }
    }
    return s;
}

}  // namespace

TEST(RenderFlow, stochastic_shaders_spp4_forward) {
    check_scene(stochastic_with_shaders(), {"hiz.algorithm=forward", "scene.width=320", "scene.height=180"});
}
TEST(RenderFlow, stochastic_shaders_spp16_zmask_time_split) {
    check_scene(stochastic_with_shaders(), {"hiz.algorithm=zmask", "scene.spp=16", "raster.tile_samples=4",
                                            "scene.width=320", "scene.height=180"});
}

#define FLOW_TEST(scene, spp, hiz)                                                                  \
    TEST(RenderFlow, scene##_spp##spp##_##hiz) {                                                     \
        check(#scene, {"scene.spp=" #spp, "hiz.algorithm=" #hiz,                                     \
                       std::string("depth.format=") + (spp == 16 ? "float32" : "unorm24")});        \
    }

FLOW_TEST(foliage, 1, none)
FLOW_TEST(foliage, 1, forward)
FLOW_TEST(foliage, 1, zmask)
FLOW_TEST(foliage, 4, none)
FLOW_TEST(foliage, 4, forward)
FLOW_TEST(foliage, 4, zmask)
FLOW_TEST(foliage, 16, none)
FLOW_TEST(foliage, 16, forward)
FLOW_TEST(foliage, 16, zmask)
FLOW_TEST(render_flow, 1, none)
FLOW_TEST(render_flow, 1, forward)
FLOW_TEST(render_flow, 1, zmask)
FLOW_TEST(render_flow, 4, none)
FLOW_TEST(render_flow, 4, forward)
FLOW_TEST(render_flow, 4, zmask)
FLOW_TEST(render_flow, 16, none)
FLOW_TEST(render_flow, 16, forward)
FLOW_TEST(render_flow, 16, zmask)
// PACKED ZMASK (128-sample tiles) and TZSLICE under the same render-state rules.
FLOW_TEST(foliage, 4, packed_zmask)
FLOW_TEST(foliage, 16, packed_zmask)
FLOW_TEST(foliage, 4, tzslice)
FLOW_TEST(foliage, 16, tzslice)
FLOW_TEST(render_flow, 4, packed_zmask)
FLOW_TEST(render_flow, 16, packed_zmask)
FLOW_TEST(render_flow, 4, tzslice)
FLOW_TEST(render_flow, 16, tzslice)

TEST(RenderFlow, render_flow_complementary_oracle) {
    check("render_flow", {"hiz.algorithm=oracle", "depth.format=float32_complementary"});
}
TEST(RenderFlow, render_flow_complementary_feedback) {
    check("render_flow", {"hiz.algorithm=feedback", "hiz.feedback_latency_ns=20", "depth.format=float32_complementary"});
}
TEST(RenderFlow, foliage_instant_feedback_functional) {
    check("foliage", {"hiz.algorithm=instant_feedback", "timing.mode=functional"});
}

// ---- several frames: through the CLI (SystemC elaborates once a process) ----

namespace {
using namespace stochz_test;

nlohmann::json cli_stats(const std::string& scene_file, const std::string& sets) {
    const std::string out = temp_dir("flow");
    CliRun r = run_cli("run --quiet --scene " + quote(scene_file) + " --out " + out + " " + sets, out);
    std::filesystem::remove_all(out);
    EXPECT_EQ(r.rc, 0) << r.err;
    return r.stats;
}

std::string write_temp(const std::string& tag, const std::string& text) {
    const std::string dir = temp_dir(tag);
    std::filesystem::create_directories(dir);
    const std::string p = dir + "/" + tag + ".json";
    std::ofstream(p) << text;
    return p;
}
}  // namespace

// The depth hash depends on the scene and the sample pattern, never on the architecture.
TEST(RenderFlow, HashIndependentOfHizCachesAndTiming) {
    std::set<std::string> hashes;
    for (const char* sets : {"--set hiz.algorithm=none", "--set hiz.algorithm=forward",
                             "--set hiz.algorithm=zmask --set hiz.zmask_layers=3", "--set hiz.algorithm=oracle",
                             "--set hiz.algorithm=instant_feedback",
                             "--set hiz.algorithm=forward --set cache.depth.size_kb=1 --set cache.hiz.size_kb=1 "
                             "--set cache.tile_table.size_kb=1",
                             "--set hiz.algorithm=zmask --set timing.mode=functional",
                             "--set shader.samples_per_cycle=1 --set shader.fifo_depth=1"}) {
        nlohmann::json st = cli_stats(scene_path("foliage.json"), sets);
        hashes.insert(st["depth_buffer"]["hash"].get<std::string>());
    }
    EXPECT_EQ(hashes.size(), 1u);
}

namespace {
// Ground, an opaque wall, then a box partly behind it with `state`.
std::string occluded_box(const std::string& state) {
    return R"({"width": 160, "height": 96,
      "camera": {"position": [0, 3, 10], "target": [0, 1, 0], "yfov_deg": 50, "znear": 0.5, "zfar": 40},
      "objects": [
        {"name": "ground", "type": "plane", "size": 24},
        {"name": "wall", "type": "box", "size": [9, 1.2, 0.3], "transform": {"translate": [0, 0.6, 2.5]}},
        {"name": "box", "type": "box", "size": 1.6, "transform": {"translate": [0, 0.8, 0]}, "state": )" +
           state + "}]}";
}
}  // namespace

// Fig. 13: the same draw shades only its passing samples early Z, every covered
// sample late Z -- with side effects even under HiZ, which may not cull it.
TEST(RenderFlow, LateZShadesMoreThanEarlyZ) {
    const std::string early = write_temp("early", occluded_box(R"({"shading_cycles": 3})"));
    const std::string late = write_temp("late", occluded_box(R"({"side_effects": true, "shading_cycles": 3})"));
    nlohmann::json late_none = cli_stats(late, "--set hiz.algorithm=none");
    for (const char* hiz : {"--set hiz.algorithm=none", "--set hiz.algorithm=forward", "--set hiz.algorithm=zmask"}) {
        nlohmann::json e = cli_stats(early, hiz), l = cli_stats(late, hiz);
        EXPECT_EQ(e["depth_buffer"]["hash"], l["depth_buffer"]["hash"]);  // side effects leave depth alone
        EXPECT_EQ(e["shader"]["samples_shaded_late_z"].get<uint64_t>(), 0u);
        // The box is the only late-Z draw; ground and wall shade the same either way.
        const uint64_t box_early = e["shader"]["samples_shaded"].get<uint64_t>() -
                                   l["shader"]["samples_shaded_early_z"].get<uint64_t>();
        const uint64_t box_late = l["shader"]["samples_shaded_late_z"].get<uint64_t>();
        EXPECT_GT(box_early, 0u) << hiz;
        EXPECT_GT(box_late, box_early) << hiz;
        EXPECT_EQ(box_late, late_none["shader"]["samples_shaded_late_z"].get<uint64_t>()) << hiz;
        EXPECT_GT(l["shader"]["busy_ns"].get<double>(), e["shader"]["busy_ns"].get<double>()) << hiz;
    }
    std::filesystem::remove_all(std::filesystem::path(early).parent_path());
    std::filesystem::remove_all(std::filesystem::path(late).parent_path());
}

namespace {
// Far ground, then a quad in front that covers every tile, then a box between
// them. rate: the quad's discard_rate.
Scene discard_wall(double rate) {
    Scene s = load_scene_json_text(R"({
      "width": 128, "height": 96,
      "camera": {"position": [0, 0, 10], "target": [0, 0, 0], "yfov_deg": 40, "znear": 1, "zfar": 50},
      "objects": [
        {"name": "ground", "type": "plane", "size": 200, "transform": {"translate": [0, 0, -20], "rotate_deg": [90, 0, 0]}},
        {"name": "quad", "type": "plane", "size": 40, "transform": {"rotate_deg": [90, 0, 0]}, "state": {"cull": "none"}},
        {"name": "box", "type": "box", "size": 3, "transform": {"translate": [0, 0, -8]}}
      ]})", "", "discard_wall.json");
    s.draws[1].shader.discard_rate = rate;
    return s;
}

// Per tile (index): largest and smallest final key.
void tile_key_range(const FrameResult& r, DepthFormat f, std::vector<uint32_t>& hi, std::vector<uint32_t>& lo) {
    const TileGeometry& geo = r.tile_geometry;
    hi.assign(r.coarse.size(), 0);
    lo.assign(r.coarse.size(), UINT32_MAX);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
            for (int s = 0; s < r.spp; ++s) {
                const size_t ti = size_t(geo.tile_index(x / geo.tile_w, y / geo.tile_h, geo.group_of(s)));
                const uint32_t k = depth_key(f, r.depth[(size_t(y) * r.width + x) * r.spp + s]);
                hi[ti] = std::max(hi[ti], k);
                lo[ti] = std::min(lo[ti], k);
            }
}

// Plain quad: full coverage sets every tile's zmax to the quad (the box is culled).
void plain_wall(const char* hiz) {
    FrameRun run = run_scene(discard_wall(0.0), {hiz});
    std::vector<uint32_t> hi, lo;
    tile_key_range(run.r, run.cfg.depth.format, hi, lo);
    EXPECT_GT(stat(run.r, "hiz", "tiles_culled"), 0u);
    // Tiles on the quad's diagonal are covered by two triangles, neither fully:
    // FORWARD cannot lower those.
    size_t lowered = 0;
    for (size_t ti = 0; ti < hi.size(); ++ti) {
        EXPECT_GE(run.r.coarse[ti].zmax_key, hi[ti]);
        lowered += run.r.coarse[ti].zmax_key < depth_key(run.cfg.depth.format, clear_word(run.cfg.depth.format));
    }
    EXPECT_GE(lowered * 4, hi.size() * 3) << "zmax not lowered by full coverage";
}

// The same quad discarding half its samples: the holes keep the ground / box,
// and the coarse zmax must still bound them (no zmax from full coverage).
void discard_wall_check(const char* hiz) {
    FrameRun run = run_scene(discard_wall(0.5), {hiz});
    const std::vector<ShaderState> sd = run.scene.shader_states();
    stochz_ref::RefResult ref = stochz_ref::reference_depth(run.r.triangles, run.r.width, run.r.height, run.r.spp,
                                                            run.cfg.scene.seed, run.cfg.depth.format, {}, nullptr,
                                                            false, &sd);
    EXPECT_TRUE(ref.depth == run.r.depth);
    EXPECT_GT(ref.discarded, 0u);
    std::vector<uint32_t> hi, lo;
    tile_key_range(run.r, run.cfg.depth.format, hi, lo);
    size_t holes = 0;
    for (size_t ti = 0; ti < hi.size(); ++ti) {
        EXPECT_GE(run.r.coarse[ti].zmax_key, hi[ti]) << "tile " << ti << ": zmax below a retained sample";
        holes += hi[ti] > lo[ti];  // the tile shows something behind the quad
    }
    EXPECT_EQ(holes, hi.size()) << "some tile has no hole: check vacuous there";
}
}  // namespace

// May discard: "each sample can have either the interpolated depth or ... its
// previous value" -- a quad covering whole tiles must not set their zmax.
TEST(RenderFlow, PlainWallSetsZmaxFromFullCoverageForward) { plain_wall("hiz.algorithm=forward"); }
TEST(RenderFlow, PlainWallSetsZmaxFromFullCoverageZmask) { plain_wall("hiz.algorithm=zmask"); }
TEST(RenderFlow, DiscardWallNeverGetsZmaxFromFullCoverageForward) { discard_wall_check("hiz.algorithm=forward"); }
TEST(RenderFlow, DiscardWallNeverGetsZmaxFromFullCoverageZmask) { discard_wall_check("hiz.algorithm=zmask"); }
TEST(RenderFlow, DiscardWallNeverGetsZmaxFromFullCoveragePackedZmask) {
    discard_wall_check("hiz.algorithm=packed_zmask");
}
TEST(RenderFlow, DiscardWallNeverGetsZmaxFromFullCoverageTzslice) { discard_wall_check("hiz.algorithm=tzslice"); }

// Bad values of the new keys: exit 2, one line naming the file and the key.
TEST(RenderFlow, BadShaderStateJsonExits2NamingTheField) {
    const std::string dir = temp_dir("bad-shader");    std::filesystem::create_directories(dir);
    struct Bad { const char* state; const char* field; };
    const Bad cases[] = {
        {R"({"discard_rate": 1.5})", "objects[0].state.discard_rate"},
        {R"({"discard_rate": "half"})", "objects[0].state.discard_rate"},
        {R"({"depth_output": 3})", "objects[0].state.depth_output"},
        {R"({"depth_output": {"offset": 2}})", "objects[0].state.depth_output.offset"},
        {R"({"depth_output": {"bias": 0.1}})", "objects[0].state.depth_output.bias"},
        {R"({"side_effects": 1})", "objects[0].state.side_effects"},
        {R"({"shading_cycles": 0})", "objects[0].state.shading_cycles"},
        {R"({"alpha_texture": {"pixels_per_texel": 2}})", "objects[0].state.alpha_texture.file"},
        {R"({"alpha_texture": "missing.png"})", "objects[0].state.alpha_texture"},
        {R"({"alpha_texture": {"file": ")" STOCHZ_SOURCE_DIR R"(/scenes/assets/leaves.png", "pixels_per_texel": -1}})",
         "objects[0].state.alpha_texture.pixels_per_texel"},
        {R"({"alpha_texture": {"file": ")" STOCHZ_SOURCE_DIR R"(/scenes/assets/leaves.png", "offset": [1]}})",
         "objects[0].state.alpha_texture.offset"},
    };
    int i = 0;
    for (const Bad& b : cases) {
        const std::string p = dir + "/bad" + std::to_string(i++) + ".json";
        std::ofstream(p) << R"({"camera": {"position": [0, 1, 5], "target": [0, 0, 0]}, "objects": [{"type": "box", "state": )"
                         << b.state << "}]}";
        CliRun r = run_cli("validate --scene " + quote(p));
        EXPECT_EQ(r.rc, 2) << b.state;
        EXPECT_NE(r.err.find(b.field), std::string::npos) << b.state << " -> " << r.err;
        EXPECT_NE(r.err.find(p), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    std::filesystem::remove_all(dir);
}
