// raster.traversal=hull (the default) against raster.traversal=brute (today's
// traversal, the reference), through the CLI as a user runs it: on every
// in-repo scene, at 1, 4 and 16 spp, and on the 5D scenes with time and lens
// tile splits, both defocus descriptors and grid8 origins, every figure of
// stats.json must be identical (depth_buffer.hash, raster.tiles_hash: every
// tile the rasterizer emits, memory.*, hiz.*, cache.*, codec.*, ztest.*, the
// simulated frame time), except the traversal's own work counters and wall
// time. Frames are small (320x180) so the whole matrix runs in CI.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "testbench/system/cli_util.h"

using namespace stochz_test;

namespace {

// The figures a traversal may change: its own work and the host's time.
const std::set<std::string> kTraversalOwn = {
    "raster.coverage_tests", "raster.bound_checks", "raster.coverage_fallbacks", "raster.sample_table_builds",
    "frame.wall_s", "frame.peak_rss_kb", "frame.wall_breakdown_s"};

void flatten(const nlohmann::json& j, const std::string& p, std::map<std::string, nlohmann::json>& out) {
    if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it) {
            if (p.empty() && it.key() == "config") continue;  // the traversal key itself differs
            flatten(it.value(), p.empty() ? it.key() : p + "." + it.key(), out);
        }
        return;
    }
    out[p] = j;
}

bool is_traversal_own(const std::string& key) {
    for (const std::string& k : kTraversalOwn)
        if (key == k || key.rfind(k + ".", 0) == 0) return true;
    return key.rfind("frame.wall", 0) == 0;
}

void expect_same(const std::string& scene, const std::string& sets) {
    const std::string base = "run --quiet --scene " + quote(scene_path(scene)) +
                             " --set scene.width=320 --set scene.height=180 " + sets;
    const std::string da = temp_dir("trav-brute"), db = temp_dir("trav-hull");
    CliRun a = run_cli(base + " --set raster.traversal=brute --out " + da, da);
    CliRun b = run_cli(base + " --set raster.traversal=hull --out " + db, db);
    ASSERT_EQ(a.rc, 0) << a.err;
    ASSERT_EQ(b.rc, 0) << b.err;
    std::map<std::string, nlohmann::json> fa, fb;
    flatten(a.stats, "", fa);
    flatten(b.stats, "", fb);
    ASSERT_TRUE(fa.count("raster.tiles_hash"));
    ASSERT_TRUE(fa.count("depth_buffer.hash"));
    int compared = 0;
    for (const auto& [k, v] : fa) {
        if (is_traversal_own(k)) continue;
        ASSERT_TRUE(fb.count(k)) << scene << " " << sets << ": " << k << " missing with hull";
        EXPECT_EQ(v, fb[k]) << scene << " " << sets << ": " << k;
        ++compared;
    }
    for (const auto& [k, v] : fb) {
        if (!is_traversal_own(k)) {
            EXPECT_TRUE(fa.count(k)) << scene << " " << sets << ": " << k << " only with hull";
        }
    }
    EXPECT_GT(compared, 100);
    // The hull traversal must have done less per-sample work on a 5D frame.
    const uint64_t ta = a.stats["raster"]["coverage_tests"], tb = b.stats["raster"]["coverage_tests"];
    if (a.stats["scene"]["effects"]["motion"] == true || a.stats["scene"]["effects"]["defocus"] == true) {
        EXPECT_LT(tb, ta) << scene << " " << sets;
    }
    std::filesystem::remove_all(da);
    std::filesystem::remove_all(db);
}

const char* kScenes[] = {"default.json", "render_states.json", "render_flow.json", "large_terrain.json",
                         "engine.json", "clearcoat.json", "foliage.json", "chess_motion.json", "chess_defocus.json",
                         "chess_motion_defocus.json", "spheres_motion.json", "camera_motion.json",
                         "skinned_motion.json"};
const char* k5D[] = {"chess_motion.json", "chess_defocus.json", "chess_motion_defocus.json", "spheres_motion.json",
                     "camera_motion.json", "skinned_motion.json"};

class TraversalAllScenes : public ::testing::TestWithParam<const char*> {};
class Traversal5D : public ::testing::TestWithParam<const char*> {};

std::string name_of(const ::testing::TestParamInfo<const char*>& i) {
    std::string s = i.param;
    return s.substr(0, s.find('.'));
}

}  // namespace

// LT (every timed figure) at 4 spp; functional at 1 and 16 spp.
TEST_P(TraversalAllScenes, SameFiguresAt1And4And16Spp) {
    expect_same(GetParam(), "--set scene.spp=4");
    expect_same(GetParam(), "--set scene.spp=1 --set timing.mode=functional");
    expect_same(GetParam(), "--set scene.spp=16 --set timing.mode=functional");
}
INSTANTIATE_TEST_SUITE_P(Scenes, TraversalAllScenes, ::testing::ValuesIn(kScenes), name_of);

TEST_P(Traversal5D, SameFiguresWithTileSplitsDescriptorsAndOrigins) {
    const std::string f16 = "--set scene.spp=16 --set timing.mode=functional ";
    expect_same(GetParam(), f16 + "--set raster.tile_samples=4 --set raster.tile_split=time");
    expect_same(GetParam(), f16 + "--set raster.tile_samples=4 --set raster.tile_split=lens");
    expect_same(GetParam(), "--set scene.spp=4 --set timing.mode=functional --set raster.defocus_coefficients=6");
    expect_same(GetParam(), "--set scene.spp=4 --set timing.mode=functional --set raster.descriptor_origin=grid8");
    // A function codec stores the descriptors the rasterizer sent; AT times every line.
    expect_same(GetParam(), "--set scene.spp=4 --set timing.mode=at --set codec.name=gpe --set codec.placement=pre "
                            "--set raster.tile_width=4 --set raster.tile_height=4");
}
INSTANTIATE_TEST_SUITE_P(Scenes, Traversal5D, ::testing::ValuesIn(k5D), name_of);
