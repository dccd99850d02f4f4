// The HiZ decision-replay checker shared by the HiZ system tests: runs a
// frame recording every coarse decision and replays each against the exact
// buffer at that moment (brute-force reference of reference.h), checks the
// final coarse buffer bounds the final depth, and that depth_buffer.hash
// equals the run with hiz.algorithm=none (the stochz binary, own process).
#pragma once
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "rtl_models/depth_function.h"
#include "rtl_models/scene.h"
#include "testbench/system/cli_util.h"
#include "testbench/system/reference.h"
#include "tlm/config.h"
#include "tlm/hiz_unit.h"
#include "tlm/system.h"

namespace hiz_replay {

using namespace stochz;


struct HizCase {
    const char* scene;
    DepthFormat format;
    std::vector<std::string> sets;
};

inline FrameResult replay(const HizCase& c, nlohmann::json* stats_out = nullptr) {
    Scene scene = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + c.scene + ".json");
    nlohmann::json cfgj = default_config_json();
    std::vector<std::string> sets = c.sets;
    sets.push_back(std::string("depth.format=") + format_name(c.format));
    for (auto& s : sets) apply_set(cfgj, s);
    Config cfg = parse_config(cfgj, "test");
    scene = resolve_scene_size(scene, cfg);
    RunOptions opt;
    opt.keep_triangles = true;
    opt.record_decisions = true;
    FrameResult r = run_frame(scene, cfg, cfgj, opt);
    if (stats_out) *stats_out = r.stats;

    std::map<std::pair<uint32_t, uint32_t>, CoarseDecision> dec;
    for (auto& d : r.decisions) dec[{d.triangle_id, d.tile_index}] = d.decision;
    const int tw = int(cfg.raster.tile_width), th = int(cfg.raster.tile_height);
    const TileGeometry& geo = r.tile_geometry;
    uint64_t bad_cull = 0, bad_pass = 0, unseen = 0, culled_samples = 0, checked = 0;
    auto visit = [&](size_t ti, int px, int py, int s, bool pass, const std::vector<uint32_t>&) {
        uint32_t tile = uint32_t(geo.tile_index(px / tw, py / th, geo.group_of(s)));
        auto it = dec.find({uint32_t(ti), tile});
        ++checked;
        if (it == dec.end()) { ++unseen; return; }
        if (it->second == CoarseDecision::Cull) { ++culled_samples; bad_cull += pass; }
        if (it->second == CoarseDecision::Pass && !pass) ++bad_pass;
    };
    DepthGlobals globals = frame_depth_globals(scene, cfg);
    stochz_ref::RefResult ref = stochz_ref::reference_depth(r.triangles, r.width, r.height, r.spp, cfg.scene.seed,
                                                            c.format, visit, &globals,
                                                            cfg.raster.defocus_coefficients == 6);
    size_t mismatches = 0;
    for (size_t i = 0; i < ref.depth.size() && i < r.depth.size(); ++i) mismatches += ref.depth[i] != r.depth[i];
    EXPECT_EQ(ref.depth.size(), r.depth.size());
    EXPECT_EQ(mismatches, 0u) << "depth buffer differs from the brute-force reference";
    EXPECT_EQ(unseen, 0u) << "covered samples of tiles HiZ never saw";
    EXPECT_EQ(bad_cull, 0u) << "tiles culled although a covered sample passes";
    EXPECT_EQ(bad_pass, 0u) << "tiles passed although a covered sample fails";
    EXPECT_GT(checked, 0u);
    // ClearCoatTest (a row of spheres) and CameraMotion (even ORACLE culls nothing) have nothing to cull.
    const std::string sc = c.scene;
    if (sc != "clearcoat" && sc != "camera_motion") { EXPECT_GT(culled_samples, 0u) << "HiZ culled nothing: checker vacuous"; }
    // The final coarse buffer (read back from memory after the HiZ cache flush) bounds every sample.
    uint64_t outside = 0;
    for (int py = 0; py < r.height; ++py)
        for (int px = 0; px < r.width; ++px)
            for (int s = 0; s < r.spp; ++s) {
                uint32_t k = depth_key(c.format, r.depth[(size_t(py) * r.width + px) * r.spp + s]);
                const CoarseEntry& e = r.coarse[size_t(geo.tile_index(px / tw, py / th, geo.group_of(s)))];
                outside += k < e.zmin_key || k > e.zmax_key;
            }
    EXPECT_EQ(outside, 0u) << "final coarse buffer does not bound the final depth";
    // render_states mixes less and greater draws: the conversions really happen.
    if (sc == "render_states" && r.stats["hiz"].contains("direction_switches")) {
        EXPECT_GT(r.stats["hiz"]["direction_switches"].get<uint64_t>(), 0u);
    }

    // Same depth_buffer.hash as without HiZ.
    std::string args = "run --quiet --scene " + stochz_test::scene_path(std::string(c.scene) + ".json");
    for (auto& s : sets)
        if (s.rfind("hiz.", 0) != 0) args += " --set " + stochz_test::quote(s);
    args += " --set hiz.algorithm=none";
    std::string out = stochz_test::temp_dir("hiz-none");
    stochz_test::CliRun none = stochz_test::run_cli(args + " --out " + out, out);
    EXPECT_EQ(none.rc, 0) << none.err;
    EXPECT_EQ(none.stats["depth_buffer"]["hash"].get<std::string>(), r.hash);
    std::filesystem::remove_all(out);
    std::printf("[hiz] scene=%s culled_samples=%llu checked=%llu culled_16=%.0f\n", c.scene,
                (unsigned long long)culled_samples, (unsigned long long)checked,
                r.stats["hiz"]["culled_16"].get<double>());
    return r;
}

inline const std::vector<std::string> kSmall = {"scene.width=480", "scene.height=270"};
inline std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

}  // namespace hiz_replay
