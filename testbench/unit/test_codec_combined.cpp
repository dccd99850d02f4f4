// Paper I's combined codec (plane encoding at <= 25% of the raw tile, depth
// offset at <= 50%), built in make_codec from the two members: which member
// wins which tile, and that the round trip stays lossless either way.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "rtl_models/codec.h"
#include "rtl_models/codec_composite.h"
#include "rtl_models/depth_format.h"

namespace stochz {
namespace {

// An 8x8x1 tile (64 samples, 4 raw lines: Paper I's 8x8-sample tile) at
// pixel (64, 32), sample at the pixel centre.
struct Tile {
    static constexpr uint32_t kN = 64;
    TileContext ctx;
    std::vector<SampleSite> sites = std::vector<SampleSite>(kN);
    std::vector<uint32_t> words = std::vector<uint32_t>(kN);
    TileFunctions fns;
    Tile() {
        ctx.format = DepthFormat::Unorm24;
        ctx.clear_word = clear_word(ctx.format);
        ctx.n = kN;
        ctx.tile_w = 8;
        ctx.tile_h = 8;
        ctx.tile_n = 1;
        ctx.sites = sites.data();
        for (uint32_t i = 0; i < kN; ++i) sites[i] = SampleSite{64.5f + float(i % 8), 32.5f + float(i / 8), 0.5f, 0, 0};
    }
};

// The tile's words as `c` decodes them (empty if it rejects the input).
std::vector<uint32_t> decoded(TileCodec& c, const Tile& t, const std::vector<uint8_t>& bytes, uint32_t lines,
                              uint8_t mode) {
    std::vector<uint32_t> back(Tile::kN);
    TileFunctions fback;
    TileSamples out;
    out.words = back.data();
    out.fns = &fback;
    if (!c.decompress(t.ctx, bytes.data(), lines, mode, out)) return {};
    return back;
}

StoredFunction plane(float A, float B, float C) {
    StoredFunction f;
    f.plane.A = A;
    f.plane.B = B;
    f.plane.C = C;
    f.plane.xr = 64.0f;
    f.plane.yr = 32.0f;
    return f;
}

TEST(CombinedCodec, TwoPlanesTakeThePlaneModeInOneLine) {
    Tile t;
    t.fns.fns = {plane(1e-4f, 2e-4f, 0.4f), plane(-3e-4f, 1e-4f, 0.6f)};
    for (uint32_t i = 0; i < Tile::kN; ++i) {
        uint8_t k = (i % 8) + (i / 8) < 8 ? 0 : 1;  // split along the anti-diagonal
        t.fns.index[i] = k;
        t.words[i] = t.fns.fns[k].word_at(t.sites[i], t.ctx);
    }
    auto c = make_codec("combined");
    ASSERT_NE(c, nullptr);
    EXPECT_TRUE(c->needs_functions());
    std::vector<uint8_t> bytes(t.ctx.raw_lines() * kLineBytes);
    TileSamples in;
    in.words = t.words.data();
    in.fns = &t.fns;
    CompressResult r = c->compress(t.ctx, in, bytes.data());
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.lines, 1u) << "25% of a 4-line tile";
    EXPECT_EQ(r.mode, 1u);
    EXPECT_EQ(decoded(*c, t, bytes, r.lines, r.mode), t.words);
}

TEST(CombinedCodec, SamplesWithoutFunctionsFallBackToDepthOffsetAtHalf) {
    Tile t;
    std::mt19937 rng(11);
    // Depths within 2^12 of each other: no plane describes them, but 14-bit
    // depth offset residuals (2 lines, 50%) do.
    for (uint32_t i = 0; i < Tile::kN; ++i) {
        t.words[i] = 0x400000u + rng() % 4096u;
        t.fns.index[i] = kNoFunction;
    }
    auto c = make_codec("combined");
    std::vector<uint8_t> bytes(t.ctx.raw_lines() * kLineBytes);
    TileSamples in;
    in.words = t.words.data();
    in.fns = &t.fns;
    CompressResult r = c->compress(t.ctx, in, bytes.data());
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.mode, 2u);
    EXPECT_EQ(r.lines, 2u);
    EXPECT_EQ(decoded(*c, t, bytes, r.lines, r.mode), t.words);

    // Full-range noise fits neither member within its budget: RAW.
    for (uint32_t i = 0; i < Tile::kN; ++i) t.words[i] = rng() & 0xffffffu;
    r = c->compress(t.ctx, in, bytes.data());
    EXPECT_FALSE(r.ok);
}

TEST(CombinedCodec, DecoderRejectsModesItDoesNotHave) {
    Tile t;
    auto c = make_codec("combined");
    std::vector<uint8_t> bytes(t.ctx.raw_lines() * kLineBytes, 0);
    std::vector<uint32_t> back(Tile::kN);
    TileFunctions fback;
    TileSamples out;
    out.words = back.data();
    out.fns = &fback;
    for (uint8_t m = 3; m < 16; ++m) EXPECT_FALSE(c->decompress(t.ctx, bytes.data(), 1, m, out)) << int(m);
    EXPECT_FALSE(c->decompress(t.ctx, bytes.data(), 3, 2, out)) << "DO above its 50% budget";
}

// codec.depth_offset.max_percent: Paper I's depth offset stops at 50% (the 6-
// and 14-bit modes of an 8x8-sample tile); a tile that needs 22-bit residuals
// (3 of 4 lines) compresses without the cap and goes RAW with it.
TEST(DepthOffsetCap, FiftyPercentDropsTheThreeLineMode) {
    Tile t;
    std::mt19937 rng(3);
    for (uint32_t i = 0; i < Tile::kN; ++i) t.words[i] = 0x200000u + rng() % (1u << 20);  // needs > 14 bits
    CodecOptions o;
    o.name = "depth_offset";
    std::vector<uint8_t> bytes(t.ctx.raw_lines() * kLineBytes);
    TileSamples in;
    in.words = t.words.data();
    auto full = make_codec(o);
    CompressResult r = full->compress(t.ctx, in, bytes.data());
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.lines, 3u);
    o.do_max_percent = 50;
    auto capped = make_codec(o);
    EXPECT_STREQ(capped->name(), "depth_offset");
    EXPECT_FALSE(capped->compress(t.ctx, in, bytes.data()).ok);
    // Within the cap it is the same codec: 14-bit residuals in 2 lines, lossless.
    for (uint32_t i = 0; i < Tile::kN; ++i) t.words[i] = 0x200000u + rng() % (1u << 13);
    r = capped->compress(t.ctx, in, bytes.data());
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.lines, 2u);
    EXPECT_EQ(decoded(*capped, t, bytes, r.lines, r.mode), t.words);
}

}  // namespace
}  // namespace stochz
