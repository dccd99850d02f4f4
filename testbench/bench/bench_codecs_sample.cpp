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
