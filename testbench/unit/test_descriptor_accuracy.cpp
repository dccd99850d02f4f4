// Accuracy of the 5D path's depth as stored, per covered sample, against an
// independent long-double evaluation from the triangle record (issue 15):
// every moving or defocused triangle of a scene is set up and rasterized as
// the pipeline does (setup_triangle, rasterize_tile), and every sample it
// covers compares its stored unorm24 word (triangle_sample_word) with
// reference_depth at that sample's (x, y, t, u, v): z/w interpolated through
// the edge functions of the vertices at (t, u, v), no descriptor involved.
// Error in LSB24 = 1 / (2^24 - 1) (the word's quantisation included).
//
// Asserted for the default descriptors (raster.descriptor_origin=local) on the
// scenes that show the problem (small, dense, moving meshes far from the
// screen origin) and the other 5D scenes: >= 99.99% of covered samples within
// 4 LSB24, none beyond 16. The screen form (Paper III as printed) must fail
// that on the new scenes, or they would not show the problem.
//
// CI runs a subset (both new scenes at 4 spp, three library scenes at a
// quarter of their size). The full table of docs/NUMERICS.md (every 5D scene
// at its own size, 4 and 16 spp, all three forms):
//   STOCHZ_ACCURACY_FULL=1 build/testbench/stochz_unit_tests --gtest_filter='DescriptorAccuracy.*'
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "rtl_models/depth_format.h"
#include "rtl_models/frontend_core.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {

constexpr double kLsb24 = 1.0 / 16777215.0;

struct Histogram {
    static constexpr int kBins = 8;  // <= 1, 2, 4, 8, 16, 64, 256, more
    static constexpr double kEdges[kBins - 1] = {1, 2, 4, 8, 16, 64, 256};
    size_t n = 0, bin[kBins] = {};
    double worst = 0;
    void add(double e) {
        ++n;
        worst = std::max(worst, e);
        int b = 0;
        while (b < kBins - 1 && e > kEdges[b]) ++b;
        ++bin[b];
    }
    size_t beyond(double lsb) const {  // lsb: one of the edges
        size_t c = 0;
        for (int b = 0; b < kBins; ++b)
            if (b > 0 ? kEdges[b - 1] >= lsb : false) c += bin[b];
        return c;
    }
    double within4_pct() const { return n ? 100.0 * double(n - beyond(4)) / double(n) : 100.0; }
};

const char* origin_name(DescriptorOrigin o) {
    return o == DescriptorOrigin::Screen ? "screen" : o == DescriptorOrigin::Grid8 ? "grid8" : "local";
}

// Every covered sample of every 5D triangle of the scene (and by descriptor kind).
Histogram measure(const Scene& scene, int spp, DescriptorOrigin origin, bool defocus6, size_t& triangles,
                  Histogram* by_kind) {
    const DepthFormat fmt = DepthFormat::Unorm24;
    FrontEndStats st;
    const std::vector<ClipTriangle> tris = transform_and_clip_scene(scene, st);
    DepthGlobals g = scene_depth_globals(scene, fmt);
    g.origin = origin;
    TileGeometry geo;
    geo.width = scene.width;
    geo.height = scene.height;
    geo.spp = spp;
    const SamplePattern pat(spp, 1);
    geo.init_groups(pat);
    Histogram h;
    TriangleSetup s;
    TileCoverage cov;
    triangles = 0;
    for (const ClipTriangle& t : tris) {
        if (t.is_static()) continue;
        if (setup_triangle(t, geo, fmt, s, &g, defocus6) != SetupResult::Ok) continue;
        ++triangles;
        for (int ty = s.py0 / geo.tile_h; ty <= s.py1 / geo.tile_h; ++ty)
            for (int tx = s.px0 / geo.tile_w; tx <= s.px1 / geo.tile_w; ++tx) {
                if (!rasterize_tile(s, pat, geo, fmt, tx, ty, cov)) continue;
                for (int i = 0; i < geo.samples_per_tile(); ++i) {
                    if (!cov.mask.test(i)) continue;
                    const int pix = i / spp, si = i % spp;
                    const int px = tx * geo.tile_w + pix % geo.tile_w, py = ty * geo.tile_h + pix / geo.tile_w;
                    const uint32_t w = triangle_sample_word(s, pat, fmt, px, py, si);
                    const SampleTUV q = pat.tuv(px, py, si);
                    const long double ref = reference_depth(t, g, geo.width, geo.height, sample_x(pat, px, si),
                                                            sample_y(pat, py, si), q.t, q.u, q.v, false);
                    const double e = std::abs(decode_depth(fmt, w) - double(ref)) / kLsb24;
                    h.add(e);
                    by_kind[int(s.fn.kind)].add(e);
                    if (e > 8 && std::getenv("STOCHZ_ACCURACY_WORST")) {
                        const DepthFunction& f = s.block_function(px, py);
                        std::printf("  worst: %s px=%d py=%d t=%.4f u=%.3f v=%.3f at=(%g %g %g %g %g) err=%.2f ref=%.9Lf\n",
                                    depth_function_name(f.kind), px, py, q.t, q.u, q.v, f.at.x, f.at.y, f.at.t, f.at.u,
                                    f.at.v, e, ref);
                    }
                }
            }
    }
    return h;
}

bool full_run() {
    const char* e = std::getenv("STOCHZ_ACCURACY_FULL");
    return e && *e && std::string(e) != "0";
}

struct Case {
    const char* scene;
    int spp;
    int width = 0, height = 0;  // 0: the scene's own size
    bool shows_problem = false; // the screen form must exceed the bounds here
};

void run_case(const Case& c, bool defocus6 = false) {
    const std::string path = std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + c.scene + ".json";
    if (!std::ifstream(path).good()) GTEST_SKIP() << path << " not present";
    Scene scene = load_scene_file(path);
    if (c.width) {
        scene.width = c.width;
        scene.height = c.height;
    }
    const bool full = full_run();
    for (DescriptorOrigin o : {DescriptorOrigin::Local, DescriptorOrigin::Screen, DescriptorOrigin::Grid8}) {
        if (!full && o == DescriptorOrigin::Grid8) continue;
        if (!full && o == DescriptorOrigin::Screen && !c.shows_problem) continue;
        const auto t0 = std::chrono::steady_clock::now();
        size_t tris = 0;
        Histogram by_kind[kDepthFunctionKinds];
        const Histogram h = measure(scene, c.spp, o, defocus6, tris, by_kind);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("[accuracy] scene=%s%s size=%dx%d spp=%d origin=%s triangles=%zu samples=%zu "
                    "le1=%zu le2=%zu le4=%zu le8=%zu le16=%zu le64=%zu le256=%zu more=%zu "
                    "within4=%.4f%% worst=%.2f s=%.1f\n",
                    c.scene, defocus6 ? "(defocus6)" : "", scene.width, scene.height, c.spp, origin_name(o), tris, h.n,
                    h.bin[0], h.bin[1], h.bin[2], h.bin[3], h.bin[4], h.bin[5], h.bin[6], h.bin[7], h.within4_pct(),
                    h.worst, secs);
        for (int k = 1; k < kDepthFunctionKinds; ++k)
            if (by_kind[k].n)
                std::printf("[accuracy]   %s samples=%zu within4=%.4f%% worst=%.2f\n", depth_function_name(DepthFunctionKind(k)),
                            by_kind[k].n, by_kind[k].within4_pct(), by_kind[k].worst);
        ASSERT_GT(h.n, 1000u) << "too few covered 5D samples: check vacuous";
        if (o == DescriptorOrigin::Local) {
            EXPECT_GE(h.within4_pct(), 99.99) << c.scene;
            EXPECT_LE(h.worst, 16.0) << c.scene;
        } else if (o == DescriptorOrigin::Screen && c.shows_problem) {
            EXPECT_TRUE(h.within4_pct() < 99.99 || h.worst > 16.0) << c.scene << ": the scene does not show the problem";
        }
    }
}

}  // namespace

// The scenes made to show the problem, at their own size (640x360).
TEST(DescriptorAccuracy, SkinnedFar) { run_case({"skinned_far", 4, 0, 0, true}); }
TEST(DescriptorAccuracy, SkinnedFarDefocus) { run_case({"skinned_far_defocus", 4, 0, 0, true}); }
TEST(DescriptorAccuracy, SkinnedFarDefocus6) { run_case({"skinned_far_defocus", 4, 0, 0, true}, true); }

// The scene library's 5D scenes (a quarter of their 960x540 in CI).
TEST(DescriptorAccuracy, LibraryScenes) {
    const bool full = full_run();
    const int w = full ? 0 : 240, hgt = full ? 0 : 135;
    for (const char* sc : {"chess_motion", "chess_defocus", "chess_motion_defocus", "camera_motion", "spheres_motion",
                           "skinned_motion"}) {
        if (!full && std::string(sc) != "chess_motion" && std::string(sc) != "chess_motion_defocus" &&
            std::string(sc) != "skinned_motion")
            continue;
        run_case({sc, 4, w, hgt});
        if (HasFatalFailure()) return;
    }
}

// 16 spp (full runs only: four times the samples).
TEST(DescriptorAccuracy, Spp16) {
    if (!full_run()) GTEST_SKIP() << "set STOCHZ_ACCURACY_FULL=1";
    for (const char* sc : {"skinned_far", "skinned_far_defocus", "chess_motion", "chess_defocus", "chess_motion_defocus",
                           "camera_motion", "spheres_motion", "skinned_motion"}) {
        run_case({sc, 16, 0, 0, std::string(sc).rfind("skinned_far", 0) == 0});
        if (HasFatalFailure()) return;
    }
    run_case({"skinned_far_defocus", 16, 0, 0, true}, true);
}
