// Coverage + depth throughput of each rasterization path (issue 3): the
// static integer path and every depth-function descriptor of the 5D path,
// on the same random triangles (about 40 px across, moving up to ~30 px or
// with a circle of confusion up to ~12 px). items/s = covered samples.
// Also: a scene without motion or defocus costs the same whether or not it
// is described with zero motion and a zero aperture (the path is chosen per
// triangle from its own data).
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "rtl_models/depth_test_core.h"
#include "rtl_models/frontend_core.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/sample_table.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {

struct PathFixture {
    TileGeometry geo;
    SamplePattern pat{4, 1};
    DepthGlobals g;
    glm::dmat4 proj = make_perspective_d3d(0.9, 16.0 / 9.0, 0.5, 100.0);
    std::vector<ClipTriangle> tris[kDepthFunctionKinds];

    PathFixture() {
        geo.width = 640; geo.height = 360; geo.spp = 4;
        const double R = 0.12, F = 8.0;
        const double c0 = -proj[0][0] * R, c1 = proj[0][0] * R / F;
        g = make_depth_globals(proj, c0, c1, proj[1][1] / proj[0][0], geo.width, geo.height, DepthFormat::Unorm24);
        std::mt19937 rng(42);
        std::uniform_real_distribution<double> U(-1, 1);
        for (int kind = 0; kind < kDepthFunctionKinds; ++kind) {
            for (int n = 0; n < 2000; ++n) {
                glm::dvec3 c(U(rng) * 5, U(rng) * 3, -8 + U(rng) * 3);
                glm::dvec3 shift(U(rng) * 0.4, U(rng) * 0.4, 0);
                ClipTriangle t;
                for (int k = 0; k < 3; ++k) {
                    glm::dvec3 p0 = c + glm::dvec3(U(rng), U(rng), U(rng)) * 0.4;
                    glm::dvec3 p1 = p0;
                    bool motion = kind == 1 || kind == 2 || kind == 5;
                    if (motion) p1 = p0 + (kind == 1 ? shift : glm::dvec3(U(rng), U(rng), 0) * 0.4);
                    t.open[k] = glm::vec4(proj * glm::dvec4(p0, 1));
                    t.close[k] = glm::vec4(proj * glm::dvec4(p1, 1));
                    if (kind == 1 && k > 0) {  // exactly equal fp32 motion vectors
                        glm::vec4 d = t.close[0] - t.open[0];
                        t.close[k] = t.open[k] + d;
                    }
                    if (kind >= 3) {
                        t.coc_open[k] = float(c0 + c1 * t.open[k].w);
                        t.coc_close[k] = float(c0 + c1 * t.close[k].w);
                    }
                }
                t.flags = RenderState{CullMode::None, CompareFunc::Less, true}.flags();
                tris[kind].push_back(t);
            }
        }
    }
};
PathFixture& pf() {
    static PathFixture f;
    return f;
}

// origin: where the descriptors are expanded (raster.descriptor_origin), the
// benchmark's argument: 0 screen (Paper III), 1 grid8, 2 local (the default).
// hull: raster.traversal=hull (the default: per-tile sample tables, made once
// and kept as a frame keeps them); otherwise the brute reference traversal.
void run_path(benchmark::State& state, int kind, DescriptorOrigin origin = DescriptorOrigin::Local, bool hull = true) {
    PathFixture& f = pf();
    f.g.origin = origin;
    const bool defocus6 = kind == int(DepthFunctionKind::Defocus6);
    static SampleTables tables(f.pat, f.geo);
    TriangleSetup s;
    TileCoverage cov;
    std::vector<uint32_t> words(size_t(f.geo.samples_per_tile()), clear_word(DepthFormat::Unorm24));
    // As the rasterizer does in LT: the hull traversal keeps each covered sample's depth
    // word and the depth test takes it instead of evaluating the depth function again.
    std::vector<uint32_t> raster_words(size_t(f.geo.samples_per_tile()));
    cov.words = hull ? raster_words.data() : nullptr;
    uint64_t samples = 0, wrong_kind = 0;
    for (auto _ : state) {
        for (const ClipTriangle& t : f.tris[kind]) {
            if (setup_triangle(t, f.geo, DepthFormat::Unorm24, s, &f.g, defocus6, hull ? &tables : nullptr) !=
                SetupResult::Ok)
                continue;
            if (s.stochastic && int(s.fn.kind) != kind) ++wrong_kind;
            for (int ty = s.py0 / 8; ty <= s.py1 / 8; ++ty)
                for (int tx = s.px0 / 8; tx <= s.px1 / 8; ++tx) {
                    if (!rasterize_tile(s, f.pat, f.geo, DepthFormat::Unorm24, tx, ty, cov)) continue;
                    samples += uint64_t(depth_test_tile(s, cov, f.pat, f.geo, DepthFormat::Unorm24, false, words.data(),
                                                               cov.has_words ? cov.words : nullptr).tested);
                }
        }
    }
    if (wrong_kind) state.SkipWithError("triangles took another path");
    state.SetItemsProcessed(int64_t(samples));
    static const char* origins[] = {"screen", "grid8", "local"};
    state.SetLabel(std::string(depth_function_name(DepthFunctionKind(kind))) +
                   (kind ? std::string(" ") + origins[int(origin)] : std::string()));
}
}  // namespace

static void BM_Path_Static(benchmark::State& s) { run_path(s, 0); }
static void BM_Path_Translation(benchmark::State& s) { run_path(s, 1, DescriptorOrigin(s.range(0))); }
static void BM_Path_VertexMotion(benchmark::State& s) { run_path(s, 2, DescriptorOrigin(s.range(0))); }
static void BM_Path_Defocus8(benchmark::State& s) { run_path(s, 3, DescriptorOrigin(s.range(0))); }
static void BM_Path_Defocus6(benchmark::State& s) { run_path(s, 4, DescriptorOrigin(s.range(0))); }
static void BM_Path_MotionDefocus(benchmark::State& s) { run_path(s, 5, DescriptorOrigin(s.range(0))); }
// Each 5D path with Paper III's screen descriptors (/origin:0) and the local
// ones (/origin:2); compare side by side, interleaved:
//   stochz_bench --benchmark_filter=Path --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true
static void BM_PathBrute_Static(benchmark::State& s) { run_path(s, 0, DescriptorOrigin::Local, false); }
static void BM_PathBrute_Translation(benchmark::State& s) { run_path(s, 1, DescriptorOrigin::Local, false); }
static void BM_PathBrute_VertexMotion(benchmark::State& s) { run_path(s, 2, DescriptorOrigin::Local, false); }
static void BM_PathBrute_Defocus8(benchmark::State& s) { run_path(s, 3, DescriptorOrigin::Local, false); }
static void BM_PathBrute_Defocus6(benchmark::State& s) { run_path(s, 4, DescriptorOrigin::Local, false); }
static void BM_PathBrute_MotionDefocus(benchmark::State& s) { run_path(s, 5, DescriptorOrigin::Local, false); }
BENCHMARK(BM_Path_Static)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Path_Translation)->ArgName("origin")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Path_VertexMotion)->ArgName("origin")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Path_Defocus8)->ArgName("origin")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Path_Defocus6)->ArgName("origin")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Path_MotionDefocus)->ArgName("origin")->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_Static)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_Translation)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_VertexMotion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_Defocus8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_Defocus6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathBrute_MotionDefocus)->Unit(benchmark::kMillisecond);

// The default scene as it is, and described with zero motion and zero aperture.
namespace {
void run_scene(benchmark::State& state, const Scene& scene) {
    TileGeometry geo;
    geo.width = scene.width; geo.height = scene.height; geo.spp = 4;
    SamplePattern pat(4, 1);
    DepthGlobals g = scene_depth_globals(scene, DepthFormat::Unorm24);
    std::vector<uint32_t> tiles(size_t(geo.tile_count()) * 256);
    uint64_t samples = 0;
    for (auto _ : state) {
        FrontEndStats st;
        std::vector<ClipTriangle> tris = transform_and_clip_scene(scene, st);
        std::fill(tiles.begin(), tiles.end(), clear_word(DepthFormat::Unorm24));
        TriangleSetup s;
        TileCoverage cov;
        for (const ClipTriangle& t : tris) {
            if (setup_triangle(t, geo, DepthFormat::Unorm24, s, &g) != SetupResult::Ok) continue;
            for (int ty = s.py0 / 8; ty <= s.py1 / 8; ++ty)
                for (int tx = s.px0 / 8; tx <= s.px1 / 8; ++tx) {
                    if (!rasterize_tile(s, pat, geo, DepthFormat::Unorm24, tx, ty, cov)) continue;
                    uint32_t* w = &tiles[size_t(ty * geo.tiles_x() + tx) * 256];
                    samples += uint64_t(depth_test_tile(s, cov, pat, geo, DepthFormat::Unorm24, false, w).tested);
                }
        }
    }
    state.SetItemsProcessed(int64_t(samples));
}
}  // namespace

static void BM_Scene_Static(benchmark::State& state) {
    static Scene s = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/large_terrain.json");
    run_scene(state, s);
}
static void BM_Scene_ZeroMotionZeroAperture(benchmark::State& state) {
    // Same scene, every draw and the camera given a "close" state equal to the open one,
    // and a lens of zero aperture: the front end must see no motion and take the static path.
    static Scene s = [] {
        Scene z = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/large_terrain.json");
        z.shutter_open = 0.0;
        z.shutter_close = 1.0 / 60.0;
        z.camera.view_close = z.camera.view;
        z.camera.lens.aperture_radius = 0.0;
        z.camera.lens.focus_distance = 10.0;
        for (auto& d : z.draws) d.model_close = d.model;
        return z;
    }();
    run_scene(state, s);
}
BENCHMARK(BM_Scene_Static)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scene_ZeroMotionZeroAperture)->Unit(benchmark::kMillisecond);
