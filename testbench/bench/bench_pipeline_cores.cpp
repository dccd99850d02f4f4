// Google Benchmark of the untimed cores the timed blocks spend their time in:
// triangle setup + tile coverage, and the per-sample depth test, on the
// triangles of the large procedural scene. Items/s = samples.
#include <benchmark/benchmark.h>

#include "rtl_models/depth_test_core.h"
#include "rtl_models/frontend_core.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {
struct Fixture {
    Scene scene;
    std::vector<ClipTriangle> tris;
    TileGeometry geo;
    Fixture() {
        scene = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/large_terrain.json");
        FrontEndStats st;
        tris = transform_and_clip_scene(scene, st);
        geo.width = scene.width;
        geo.height = scene.height;
        geo.spp = 4;
    }
};
Fixture& fx() {
    static Fixture f;
    return f;
}
}  // namespace

static void BM_SetupAndCoverage(benchmark::State& state) {
    Fixture& f = fx();
    SamplePattern pat(4, 1);
    TriangleSetup s;
    TileCoverage cov;
    uint64_t samples = 0;
    for (auto _ : state) {
        for (const ClipTriangle& t : f.tris) {
            if (setup_triangle(t, f.geo, DepthFormat::Unorm24, s) != SetupResult::Ok) continue;
            for (int ty = s.py0 / 8; ty <= s.py1 / 8; ++ty)
                for (int tx = s.px0 / 8; tx <= s.px1 / 8; ++tx)
                    if (rasterize_tile(s, pat, f.geo, DepthFormat::Unorm24, tx, ty, cov)) samples += uint64_t(cov.covered);
        }
    }
    state.SetItemsProcessed(int64_t(samples));
    state.counters["triangles"] = double(f.tris.size());
}
BENCHMARK(BM_SetupAndCoverage)->Unit(benchmark::kMillisecond);

static void BM_SetupCoverageDepthTest(benchmark::State& state) {
    Fixture& f = fx();
    SamplePattern pat(4, 1);
    TriangleSetup s;
    TileCoverage cov;
    std::vector<uint32_t> tiles(size_t(f.geo.tile_count()) * 256, clear_word(DepthFormat::Unorm24));
    uint64_t samples = 0;
    for (auto _ : state) {
        for (const ClipTriangle& t : f.tris) {
            if (setup_triangle(t, f.geo, DepthFormat::Unorm24, s) != SetupResult::Ok) continue;
            for (int ty = s.py0 / 8; ty <= s.py1 / 8; ++ty)
                for (int tx = s.px0 / 8; tx <= s.px1 / 8; ++tx) {
                    if (!rasterize_tile(s, pat, f.geo, DepthFormat::Unorm24, tx, ty, cov)) continue;
                    uint32_t* w = &tiles[size_t(ty * f.geo.tiles_x() + tx) * 256];
                    samples += uint64_t(depth_test_tile(s, cov, pat, f.geo, DepthFormat::Unorm24, false, w).tested);
                }
        }
    }
    state.SetItemsProcessed(int64_t(samples));
}
BENCHMARK(BM_SetupCoverageDepthTest)->Unit(benchmark::kMillisecond);
