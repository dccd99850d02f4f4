// Google Benchmark of the sample codecs: tiles/s compress and decompress on a
// fixed set of tiles -- moving planes (what the codecs are for), two-surface
// tiles and random ones -- of the real sample pattern. Arg 0: 8x8x1 (64
// samples), arg 1: 8x8x4 (256 samples). Items/s = tiles.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "rtl_models/codec.h"
#include "rtl_models/tile_sites.h"

using namespace stochz;

namespace {

struct TileSet {
    TileContext ctx;
    std::vector<SampleSite> sites;
    std::vector<std::vector<uint32_t>> tiles;
    explicit TileSet(int shape) {
        const int w = 8, h = 8, n = shape == 0 ? 1 : 4, spp = 4;
        SamplePattern pat(spp, 1);
        TileGeometry geo;
        geo.width = geo.height = 64;
        geo.tile_w = w;
        geo.tile_h = h;
        geo.spp = spp;
        geo.tile_samples = n;
        geo.init_groups(pat);
        ctx.format = DepthFormat::Unorm24;
        ctx.clear_word = clear_word(ctx.format);
        ctx.tile_w = w;
        ctx.tile_h = h;
        ctx.tile_n = n;
        ctx.n = uint32_t(w * h * n);
        sites.resize(ctx.n);
        tile_sample_sites(pat, geo, 2, 3, 0, sites.data());
        ctx.sites = sites.data();
        std::mt19937_64 rng(1);
        const float x0 = std::floor(sites[0].x), y0 = std::floor(sites[0].y);
        for (int k = 0; k < 64; ++k) {
            std::vector<uint32_t> t(ctx.n);
            const float A = std::ldexp(1.0f, -int(8 + rng() % 10)), B = std::ldexp(1.0f, -int(8 + rng() % 10));
            const float V = float(rng() % 8), C = 0.2f + 0.6f * float(rng() % 1000) / 1000.0f;
            for (uint32_t i = 0; i < ctx.n; ++i) {
                const SampleSite& s = sites[i];
                float z = C + A * (s.x - x0 - V * s.t) + B * (s.y - y0);
                if (k % 4 == 1 && s.x - x0 > 4) z += 0.1f;       // two surfaces
                t[i] = encode_depth(ctx.format, z);
                if (k % 4 == 2) t[i] = uint32_t(rng() & 0xffffff);  // random
                if (k % 4 == 3 && s.y - y0 > 5) t[i] = ctx.clear_word;  // partly cleared
            }
            tiles.push_back(std::move(t));
        }
    }
};

TileSet& set(int shape) {
    static TileSet a(0), b(1);
    return shape == 0 ? a : b;
}

void run_compress(benchmark::State& state, const char* name) {
    TileSet& ts = set(int(state.range(0)));
    auto c = make_codec(name);
    std::vector<uint8_t> buf(ts.ctx.raw_lines() * kLineBytes);
    uint64_t n = 0, lines = 0;
    for (auto _ : state) {
        for (auto& t : ts.tiles) {
            TileSamples in;
            in.words = t.data();
            CompressResult r = c->compress(ts.ctx, in, buf.data());
            lines += r.ok ? r.lines : ts.ctx.raw_lines();
            benchmark::DoNotOptimize(r);
            ++n;
        }
    }
    state.SetItemsProcessed(int64_t(n));
    state.counters["lines_per_tile"] = double(lines) / double(n);
}

void run_decompress(benchmark::State& state, const char* name) {
    TileSet& ts = set(int(state.range(0)));
    auto c = make_codec(name);
    struct Enc {
        std::vector<uint8_t> bytes;
        CompressResult r;
    };
    std::vector<Enc> enc;
    for (auto& t : ts.tiles) {
        Enc e;
        e.bytes.resize(ts.ctx.raw_lines() * kLineBytes);
        TileSamples in;
        in.words = t.data();
        e.r = c->compress(ts.ctx, in, e.bytes.data());
        if (e.r.ok) enc.push_back(std::move(e));
    }
    std::vector<uint32_t> out(ts.ctx.n);
    uint64_t n = 0;
    for (auto _ : state) {
        for (auto& e : enc) {
            TileSamples o;
            o.words = out.data();
            benchmark::DoNotOptimize(c->decompress(ts.ctx, e.bytes.data(), e.r.lines, e.r.mode, o));
            ++n;
        }
    }
    state.SetItemsProcessed(int64_t(n));
}

}  // namespace

#define CODEC_BENCH(tag, name)                                                                 \
    static void BM_Compress_##tag(benchmark::State& s) { run_compress(s, name); }             \
    static void BM_Decompress_##tag(benchmark::State& s) { run_decompress(s, name); }         \
    BENCHMARK(BM_Compress_##tag)->Arg(0)->Arg(1);                                             \
    BENCHMARK(BM_Decompress_##tag)->Arg(0)->Arg(1);

CODEC_BENCH(DepthOffset, "depth_offset")
CODEC_BENCH(Anchor, "anchor")
CODEC_BENCH(Aham11, "aham11")
CODEC_BENCH(Aham11Do, "aham11_do")

// ---- final depth buffers of real scenes: lines a tile per codec ----------
// Renders a scene functionally (front end, setup, coverage, depth test; no
// caches), then compresses every tile of the final buffer that is not all
// cleared with each codec. Counters: compressed lines / raw lines over those
// tiles (RAW tiles count at raw size). A snapshot of the final frame, not the
// bandwidth through the depth cache (that is the timed model's figure).
// Args: scene (0 chess_motion, 1 engine, 2 spheres_motion), tile (0: 4x4x4, 1: 8x8x4), format (0 unorm24, 1 float32_complementary).
#include "rtl_models/depth_test_core.h"
#include "rtl_models/frontend_core.h"
#include "rtl_models/scene.h"

static void BM_SceneFinalBufferLines(benchmark::State& state) {
    static const char* scenes[] = {"chess_motion", "engine", "spheres_motion"};
    const char* sname = scenes[state.range(0)];
    const int tw = state.range(1) == 0 ? 4 : 8;
    const DepthFormat fmt = state.range(2) == 0 ? DepthFormat::Unorm24 : DepthFormat::Float32Complementary;
    Scene scene = load_scene_file(std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + sname + ".json");
    FrontEndStats st;
    std::vector<ClipTriangle> tris = transform_and_clip_scene(scene, st);
    const DepthGlobals globals = scene_depth_globals(scene, fmt);
    TileGeometry geo;
    geo.width = scene.width;
    geo.height = scene.height;
    geo.tile_w = geo.tile_h = tw;
    geo.spp = 4;
    geo.tile_samples = 4;
    SamplePattern pat(4, 1);
    geo.init_groups(pat);
    const uint32_t ns = uint32_t(geo.samples_per_tile());
    std::vector<uint32_t> buf(size_t(geo.tile_count()) * ns, clear_word(fmt));
    TriangleSetup s;
    TileCoverage cov;
    for (const ClipTriangle& t : tris) {
        if (setup_triangle(t, geo, fmt, s, &globals) != SetupResult::Ok) continue;
        for (int ty = s.py0 / tw; ty <= s.py1 / tw; ++ty)
            for (int tx = s.px0 / tw; tx <= s.px1 / tw; ++tx)
                if (rasterize_tile(s, pat, geo, fmt, tx, ty, cov))
                    depth_test_tile(s, cov, pat, geo, fmt, false, &buf[size_t(geo.tile_index(tx, ty, 0)) * ns]);
    }
    const char* names[] = {"depth_offset", "anchor", "aham11", "aham11_do"};
    std::unique_ptr<TileCodec> codecs[4];
    CodecOptions o32;
    o32.do_ref_bits = 32;
    for (int c = 0; c < 4; ++c) {
        CodecOptions o = o32;
        o.name = names[c];
        codecs[c] = make_codec(o);
    }
    auto do16 = make_codec("depth_offset");
    TileContext ctx;
    ctx.format = fmt;
    ctx.clear_word = clear_word(fmt);
    ctx.tile_w = ctx.tile_h = uint32_t(tw);
    ctx.tile_n = 4;
    ctx.n = ns;
    std::vector<SampleSite> sites(ns);
    ctx.sites = sites.data();
    std::vector<uint8_t> out(ctx.raw_lines() * kLineBytes);
    uint64_t raw = 0, lines[5] = {};
    for (auto _ : state) {
        raw = 0;
        for (auto& l : lines) l = 0;
        for (int ty = 0; ty < geo.tiles_y(); ++ty)
            for (int tx = 0; tx < geo.tiles_x(); ++tx) {
                uint32_t* w = &buf[size_t(geo.tile_index(tx, ty, 0)) * ns];
                bool any = false;
                for (uint32_t i = 0; i < ns && !any; ++i) any = w[i] != ctx.clear_word;
                if (!any) continue;  // fast-cleared tiles cost nothing in any codec
                tile_sample_sites(pat, geo, tx, ty, 0, sites.data());
                raw += ctx.raw_lines();
                TileSamples in;
                in.words = w;
                for (int c = 0; c < 5; ++c) {
                    TileCodec& k = c < 4 ? *codecs[c] : *do16;
                    const CompressResult r = k.compress(ctx, in, out.data());
                    lines[c] += r.ok ? r.lines : ctx.raw_lines();
                }
            }
    }
    state.counters["do32"] = double(lines[0]) / double(raw);
    state.counters["do16"] = double(lines[4]) / double(raw);
    state.counters["anchor"] = double(lines[1]) / double(raw);
    state.counters["aham11"] = double(lines[2]) / double(raw);
    state.counters["aham11_do"] = double(lines[3]) / double(raw);
    state.counters["tiles"] = double(raw) / double(ctx.raw_lines());
    state.SetLabel(std::string(sname) + (tw == 4 ? " 4x4x4 " : " 8x8x4 ") + format_name(fmt));
}
BENCHMARK(BM_SceneFinalBufferLines)
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
