// Google Benchmark of the function codecs (plane encoding, GPE): compress and
// decompress of one tile holding a few rasterizer functions. Items/s = tiles.
// Tiles are built by setting up real triangles (static, translating,
// per-vertex moving, defocused) and assigning samples round-robin in bands,
// so the cost is the codec's, not the rasterizer's.
#include <benchmark/benchmark.h>

#include <cstring>
#include <random>
#include <vector>

#include "rtl_models/codec_function.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"
#include "rtl_models/tile_sites.h"

using namespace stochz;

namespace {
struct BenchTile {
    SamplePattern pat;
    TileGeometry geo;
    DepthGlobals g;
    std::vector<SampleSite> sites;
    TileContext ctx;
    TileFunctions fns;
    std::vector<uint32_t> words;

    // kind: StaticPlane, Translation, VertexMotion or Defocus8; nf functions.
    BenchTile(int tw, int th, int tn, int spp, DepthFunctionKind kind, int nf) : pat(spp, 1) {
        geo.width = 64;
        geo.height = 64;
        geo.tile_w = tw;
        geo.tile_h = th;
        geo.spp = spp;
        geo.tile_samples = tn;
        geo.init_groups(pat);
        glm::dmat4 proj = make_perspective_d3d(0.9, 1.0, 0.5, 80.0);
        g = make_depth_globals(proj, -proj[0][0] * 0.08, proj[0][0] * 0.08 / 6.0, 1.0, 64, 64, DepthFormat::Unorm24);
        sites.resize(geo.samples_per_tile());
        tile_sample_sites(pat, geo, 1, 1, 0, sites.data());
        ctx.format = DepthFormat::Unorm24;
        ctx.clear_word = clear_word(ctx.format);
        ctx.n = uint32_t(geo.samples_per_tile());
        ctx.tile_w = uint32_t(tw);
        ctx.tile_h = uint32_t(th);
        ctx.tile_n = uint32_t(geo.n());
        ctx.sites = sites.data();
        ctx.globals = &g;
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> U(0, 1);
        auto clip = [&](double sx, double sy, double w) {
            double z = -proj[2][2] * w + proj[3][2];
            return glm::vec4(float((2 * sx / 64 - 1) * w), float((1 - 2 * sy / 64) * w), float(z), float(w));
        };
        while (int(fns.fns.size()) < nf) {
            ClipTriangle t;
            for (int k = 0; k < 3; ++k) {
                double sx = 4 + U(rng) * 40, sy = 4 + U(rng) * 40, w = 2 + U(rng) * 6;
                t.open[k] = t.close[k] = clip(sx, sy, w);
                if (kind == DepthFunctionKind::VertexMotion) t.close[k] = clip(sx + 3 * U(rng), sy, w + 0.3 * U(rng));
                if (kind == DepthFunctionKind::Defocus8) {
                    t.coc_open[k] = t.coc_close[k] = float(-proj[0][0] * 0.08 + proj[0][0] * 0.08 / 6.0 * w);
                }
            }
            if (kind == DepthFunctionKind::Translation)
                for (int k = 0; k < 3; ++k) t.close[k] = t.open[k] + glm::vec4(0.05f, 0.0f, 0.0f, 0.0f);
            TriangleSetup s;
            if (setup_triangle(t, geo, ctx.format, s, &g) != SetupResult::Ok) continue;
            StoredFunction f;
            if (s.stochastic) {
                f.kind = s.fn.kind;
                f.fn = s.fn;
            } else {
                f.plane = s.plane;
            }
            fns.fns.push_back(f);
        }
        words.resize(ctx.n);
        for (uint32_t i = 0; i < ctx.n; ++i) {
            fns.index[i] = uint8_t((i * uint32_t(nf)) / ctx.n);  // bands
            words[i] = fns.fns[fns.index[i]].word_at(sites[i], ctx);
        }
    }
};

void run_compress(benchmark::State& state, TileCodec& codec, BenchTile& t) {
    std::vector<uint8_t> buf(t.ctx.raw_lines() * kLineBytes);
    TileFunctions f = t.fns;
    TileSamples in;
    in.words = t.words.data();
    in.fns = &f;
    uint32_t lines = 0;
    for (auto _ : state) {
        CompressResult r = codec.compress(t.ctx, in, buf.data());
        lines = r.lines;
        benchmark::DoNotOptimize(buf.data());
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["lines"] = lines;
}

void run_decompress(benchmark::State& state, TileCodec& codec, BenchTile& t) {
    std::vector<uint8_t> buf(t.ctx.raw_lines() * kLineBytes);
    TileFunctions f = t.fns, outf;
    TileSamples in;
    in.words = t.words.data();
    in.fns = &f;
    CompressResult r = codec.compress(t.ctx, in, buf.data());
    if (!r.ok) {
        state.SkipWithError("tile did not compress");
        return;
    }
    std::vector<uint32_t> words(t.ctx.n);
    TileSamples out;
    out.words = words.data();
    out.fns = &outf;
    for (auto _ : state) {
        bool ok = codec.decompress(t.ctx, buf.data(), r.lines, r.mode, out);
        benchmark::DoNotOptimize(ok);
        benchmark::DoNotOptimize(words.data());
    }
    if (words != t.words) state.SkipWithError("round trip differs");
    state.SetItemsProcessed(state.iterations());
    state.counters["lines"] = r.lines;
}
}  // namespace

static void BM_PlaneCompress_8x8x1_4planes(benchmark::State& state) {
    BenchTile t(8, 8, 1, 1, DepthFunctionKind::StaticPlane, 4);
    PlaneCodec c(4);
    run_compress(state, c, t);
}
static void BM_PlaneDecompress_8x8x1_4planes(benchmark::State& state) {
    BenchTile t(8, 8, 1, 1, DepthFunctionKind::StaticPlane, 4);
    PlaneCodec c(4);
    run_decompress(state, c, t);
}
static void BM_GpeCompress_16x16x1_3translation(benchmark::State& state) {
    BenchTile t(16, 16, 1, 4, DepthFunctionKind::Translation, 3);
    GpeCodec c;
    run_compress(state, c, t);
}
static void BM_GpeDecompress_16x16x1_3translation(benchmark::State& state) {
    BenchTile t(16, 16, 1, 4, DepthFunctionKind::Translation, 3);
    GpeCodec c;
    run_decompress(state, c, t);
}
static void BM_GpeCompress_8x8x4_3vertexmotion(benchmark::State& state) {
    BenchTile t(8, 8, 4, 16, DepthFunctionKind::VertexMotion, 3);
    GpeCodec c;
    run_compress(state, c, t);
}
static void BM_GpeDecompress_8x8x4_3vertexmotion(benchmark::State& state) {
    BenchTile t(8, 8, 4, 16, DepthFunctionKind::VertexMotion, 3);
    GpeCodec c;
    run_decompress(state, c, t);
}
static void BM_GpeDecompress_8x8x4_4defocus8(benchmark::State& state) {
    BenchTile t(8, 8, 4, 16, DepthFunctionKind::Defocus8, 4);
    GpeCodec c;
    run_decompress(state, c, t);
}
BENCHMARK(BM_PlaneCompress_8x8x1_4planes);
BENCHMARK(BM_PlaneDecompress_8x8x1_4planes);
BENCHMARK(BM_GpeCompress_16x16x1_3translation);
BENCHMARK(BM_GpeDecompress_16x16x1_3translation);
BENCHMARK(BM_GpeCompress_8x8x4_3vertexmotion);
BENCHMARK(BM_GpeDecompress_8x8x4_3vertexmotion);
BENCHMARK(BM_GpeDecompress_8x8x4_4defocus8);
