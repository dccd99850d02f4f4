// Unit tests of the sample codecs (depth offset, anchor, AHAM11, composite):
// lossless round trips on random, adversarial and smooth tiles in every
// format and tile shape, line counts checked against plain re-computations or
// by hand, opportunistic depth offset with hints, and decoder fuzzing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <vector>

#include "rtl_models/codec.h"
#include "rtl_models/codec_aham.h"
#include "rtl_models/codec_anchor.h"
#include "rtl_models/codec_composite.h"
#include "rtl_models/bit_io.h"
#include "rtl_models/codec_depth_offset.h"
#include "rtl_models/tile_sites.h"

using namespace stochz;

namespace {

const DepthFormat kFormats[] = {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Unorm32,
                                DepthFormat::Float32, DepthFormat::Float32Complementary};

struct Shape {
    int w, h, n, spp;
};
// 8x8x1 (Paper I), 4x4x4 and 8x8x4 (Paper II), 16x16x1 (Paper III, 4 spp).
const Shape kShapes[] = {{8, 8, 1, 4}, {4, 4, 4, 16}, {8, 8, 4, 4}, {16, 16, 1, 4}};

// A tile of a real sample pattern: context, sites and storage.
struct Tile {
    TileContext ctx;
    std::vector<SampleSite> sites;
    std::vector<uint32_t> words;
    Tile(DepthFormat f, const Shape& s, int tx = 1, int ty = 2, uint64_t seed = 7) {
        SamplePattern pat(s.spp, seed);
        TileGeometry geo;
        geo.width = 64;
        geo.height = 64;
        geo.tile_w = s.w;
        geo.tile_h = s.h;
        geo.spp = s.spp;
        geo.tile_samples = s.n;
        geo.init_groups(pat);
        ctx.format = f;
        ctx.clear_word = clear_word(f);
        ctx.tile_w = s.w;
        ctx.tile_h = s.h;
        ctx.tile_n = s.n;
        ctx.n = uint32_t(s.w * s.h * s.n);
        sites.resize(ctx.n);
        tile_sample_sites(pat, geo, tx, ty, 0, sites.data());
        ctx.sites = sites.data();
        words.assign(ctx.n, ctx.clear_word);
    }
};

uint32_t word_of_key(DepthFormat f, uint32_t key) { return key_to_stored(f, key); }

// Smallest and largest key a format stores for depths in [0, 1].
uint32_t min_key(DepthFormat f) { return depth_key(f, encode_depth(f, is_complementary(f) ? 1.0f : 0.0f)); }
uint32_t max_key(DepthFormat f) { return depth_key(f, clear_word(f)); }

// Round trip through `c`: returns the compress result; fails the test on any loss.
CompressResult round_trip(TileCodec& c, Tile& t, const RefHint* hint = nullptr, TileSamples* dec_out = nullptr) {
    std::vector<uint8_t> buf(t.ctx.raw_lines() * kLineBytes + 64, 0xcd);
    TileSamples in;
    in.words = t.words.data();
    in.hint = hint;
    const std::vector<uint32_t> before = t.words;
    CompressResult r = c.compress(t.ctx, in, buf.data());
    EXPECT_EQ(t.words, before) << "compress modified its input";
    if (!r.ok) return r;
    EXPECT_GE(r.lines, 1u);
    EXPECT_LT(r.lines, t.ctx.raw_lines());
    EXPECT_GE(r.mode, 1);
    EXPECT_LE(r.mode, 15);
    std::vector<uint32_t> out(t.ctx.n, 0x5a5a5a5a);
    TileSamples o;
    o.words = out.data();
    EXPECT_TRUE(c.decompress(t.ctx, buf.data(), r.lines, r.mode, o)) << c.name() << " mode " << int(r.mode);
    for (uint32_t i = 0; i < t.ctx.n; ++i) {
        if (out[i] != t.words[i]) {
            ADD_FAILURE() << c.name() << " mode " << c.mode_name(r.mode) << " sample " << i << ": got " << std::hex
                          << out[i] << " want " << t.words[i];
            break;
        }
    }
    if (dec_out) *dec_out = o;
    return r;
}

// ---- plain reference of the depth offset line count (Paper I §3.2.1) ----
// Written from the spec, independently of the codec: refs quantised to
// ref_bits of the key (lo down, hi up), then the fewest lines L whose
// n = (512 L - 2 R) / S - 1 residual bits reach every sample from zmin or zmax.
uint32_t ref_do_lines(const Tile& t, uint32_t ref_bits, uint32_t lo, uint32_t hi) {
    const uint32_t kb = t.ctx.format == DepthFormat::Unorm16 ? 16 : t.ctx.format == DepthFormat::Unorm24 ? 24 : 32;
    bool clears = false, any = false;
    for (uint32_t w : t.words) (w == t.ctx.clear_word ? clears : any) = true;
    uint64_t zmin = lo, zmax = hi;
    if (!any) {
        zmin = 0;
        zmax = 1;
    }
    if (ref_bits == 16 && kb > 16 && any) {
        const uint32_t sh = kb - 16;
        zmin = (zmin >> sh) << sh;
        zmax = ((zmax >> sh) << sh) + ((1u << sh) - 1);
    }
    if (clears && any && (zmin >> (kb - std::min(kb, ref_bits))) == (zmax >> (kb - std::min(kb, ref_bits)))) {
        // the codec widens equal refs by one quantisation step to flag clears
        const uint32_t sh = ref_bits == 16 && kb > 16 ? kb - 16 : 0;
        const uint64_t kmax = kb == 32 ? 0xffffffffull : (1ull << kb) - 1;
        if ((zmax >> sh) < (kmax >> sh)) zmax += uint64_t(1) << sh;
        else zmin -= uint64_t(1) << sh;
    }
    const uint32_t raw = t.ctx.raw_lines();
    for (uint32_t L = 1; L < raw && L <= 15; ++L) {
        const int64_t bits = int64_t(L) * 512 - 2 * int64_t(ref_bits);
        if (bits < int64_t(t.ctx.n)) continue;
        const int n = int(bits / t.ctx.n) - 1;
        const uint64_t top = (uint64_t(1) << n) - 1;
        bool fits = true;
        for (uint32_t w : t.words) {
            if (w == t.ctx.clear_word) continue;
            const uint64_t k = depth_key(t.ctx.format, w);
            const bool from_min = k - zmin <= top;
            const bool from_max = zmax - k + (clears ? 1 : 0) <= top;  // 2^n - 1 from zmax is the clear code
            if (!from_min && !from_max) fits = false;
        }
        if (fits) return L;
    }
    return 0;
}
uint32_t ref_do_lines(const Tile& t, uint32_t ref_bits) {
    uint32_t lo = 0xffffffffu, hi = 0;
    for (uint32_t w : t.words)
        if (w != t.ctx.clear_word) {
            lo = std::min(lo, depth_key(t.ctx.format, w));
            hi = std::max(hi, depth_key(t.ctx.format, w));
        }
    return ref_do_lines(t, ref_bits, lo, hi);
}

// Random tile: one or two clusters of keys of random spread, some cleared.
void fill_random(Tile& t, std::mt19937_64& rng) {
    const DepthFormat f = t.ctx.format;
    const uint64_t lo = min_key(f), hi = max_key(f);
    auto pick = [&](uint64_t a, uint64_t b) { return a + rng() % (b - a + 1); };
    const int spread_bits = int(rng() % 33);
    const uint64_t spread = spread_bits == 0 ? 0 : (uint64_t(1) << spread_bits) - 1;
    const uint64_t base0 = pick(lo, hi), base1 = pick(lo, hi);
    const int clear_pct = int(rng() % 4) == 0 ? 0 : int(rng() % 101);
    const bool two = rng() & 1;
    for (auto& w : t.words) {
        if (int(rng() % 100) < clear_pct) {
            w = t.ctx.clear_word;
            continue;
        }
        const uint64_t base = two && (rng() & 1) ? base1 : base0;
        uint64_t k = base + (spread ? rng() % (spread + 1) : 0);
        k = std::min(k, hi);
        w = word_of_key(f, uint32_t(k));
    }
}

// Smooth tile: a real plane depth = C + A (x - xr) + B (y - yr) evaluated at the sites.
void fill_plane(Tile& t, float C, float A, float B) {
    const float xr = std::floor(t.sites[0].x), yr = std::floor(t.sites[0].y);
    DepthPlane p{A, B, C, xr, yr};
    for (uint32_t i = 0; i < t.ctx.n; ++i) t.words[i] = encode_depth(t.ctx.format, p.eval(t.sites[i].x, t.sites[i].y));
}

// Decoder fuzz: random bytes, line counts and modes. Never crash or read past
// the given lines (the buffer ends exactly there, so ASan would see it), and
// reject every lines/mode pair the codec cannot have produced.
void fuzz_decoder(TileCodec& c, const Tile& t, uint32_t calls, uint64_t seed,
                  const std::function<bool(uint32_t lines, uint8_t mode)>& pair_valid) {
    std::mt19937_64 rng(seed);
    std::vector<uint32_t> out(t.ctx.n);
    uint32_t accepted = 0;
    for (uint32_t k = 0; k < calls; ++k) {
        const uint32_t lines = 1 + uint32_t(rng() % 16);
        const uint8_t mode = uint8_t(rng() % 16);
        std::vector<uint8_t> bytes(lines * kLineBytes);
        const int style = int(rng() % 4);
        for (auto& b : bytes) b = style == 0 ? uint8_t(rng()) : style == 1 ? 0 : style == 2 ? 0xff : uint8_t(rng() & rng());
        TileSamples o;
        o.words = out.data();
        const bool ok = c.decompress(t.ctx, bytes.data(), lines, mode, o);
        if (ok) {
            ++accepted;
            EXPECT_TRUE(pair_valid(lines, mode)) << c.name() << " accepted lines " << lines << " mode " << int(mode);
        }
    }
    (void)accepted;
}

}  // namespace

// ============================ depth offset ============================

TEST(DepthOffset, ResidualWidthsArePaperIs) {
    // 8x8x1 (and 4x4x4): 6/14/22 bits for 1/2/3 lines, at 16- and 32-bit refs.
    for (uint32_t R : {16u, 32u}) {
        EXPECT_EQ(DepthOffsetCodec::residual_bits(64, 1, R), 6);
        EXPECT_EQ(DepthOffsetCodec::residual_bits(64, 2, R), 14);
        EXPECT_EQ(DepthOffsetCodec::residual_bits(64, 3, R), 22);
        // 256-sample tiles (8x8x4, 16x16x1): n = 2L - 2 for L = 1..15.
        for (uint32_t L = 1; L <= 15; ++L) EXPECT_EQ(DepthOffsetCodec::residual_bits(256, L, R), int(2 * L - 2));
    }
    // 32 samples, 1 line: the refs' width matters: (512-32)/32-1 = 14, (512-64)/32-1 = 13.
    EXPECT_EQ(DepthOffsetCodec::residual_bits(32, 1, 16), 14);
    EXPECT_EQ(DepthOffsetCodec::residual_bits(32, 1, 32), 13);
    // 1024 samples in one line: not even the selector bits fit.
    EXPECT_EQ(DepthOffsetCodec::residual_bits(1024, 1, 16), -1);
    DepthOffsetCodec c(32);
    Tile t(DepthFormat::Unorm24, kShapes[0]);
    EXPECT_EQ(DepthOffsetCodec::max_mode(t.ctx), 3u);
    std::vector<uint8_t> buf(256);
    TileSamples in;
    in.words = t.words.data();
    c.compress(t.ctx, in, buf.data());
    EXPECT_STREQ(c.mode_name(1), "do6");
    EXPECT_STREQ(c.mode_name(2), "do14");
    EXPECT_STREQ(c.mode_name(3), "do22");
    EXPECT_STREQ(c.mode_name(0), "raw");
}

TEST(DepthOffset, LayoutBitsByHand) {
    // unorm24, 8x8x1, 32-bit refs: keys 1000 except sample 1 = 1003, sample 2 cleared.
    // zmin 1000, zmax 1003, clears -> stored A = 1003, B = 1000 (A > B flags clears);
    // one line, n = 6; selectors at bit 64: s2 = 1 (clear code); residuals from
    // bit 128: s0 = 0, s1 = 3, s2 = 63 (2^6 - 1), the rest 0.
    Tile t(DepthFormat::Unorm24, kShapes[0]);
    std::fill(t.words.begin(), t.words.end(), 1000u);
    t.words[1] = 1003;
    t.words[2] = t.ctx.clear_word;
    DepthOffsetCodec c(32);
    std::vector<uint8_t> buf(256, 0xaa);
    TileSamples in;
    in.words = t.words.data();
    CompressResult r = c.compress(t.ctx, in, buf.data());
    ASSERT_TRUE(r.ok);
    ASSERT_EQ(r.lines, 1u);
    auto bits = [&](uint32_t pos, uint32_t w) {
        uint32_t v = 0;
        for (uint32_t i = 0; i < w; ++i) v |= uint32_t((buf[(pos + i) / 8] >> ((pos + i) % 8)) & 1) << i;
        return v;
    };
    EXPECT_EQ(bits(0, 32), 1003u);
    EXPECT_EQ(bits(32, 32), 1000u);
    for (uint32_t i = 0; i < 64; ++i) EXPECT_EQ(bits(64 + i, 1), i == 2 ? 1u : 0u) << i;
    EXPECT_EQ(bits(128, 6), 0u);
    EXPECT_EQ(bits(134, 6), 3u);
    EXPECT_EQ(bits(140, 6), 63u);
    for (uint32_t p = 146; p < 512; p += 16) EXPECT_EQ(bits(p, std::min(16u, 512 - p)), 0u);
    // 16-bit refs: top 16 of the 24 key bits: 1000 >> 8 = 3 both, equal with
    // clears -> B widened to 4, stored (4, 3): zmin 0x300, zmax 0x4ff.
    DepthOffsetCodec c16(16);
    TileSamples dec;
    r = round_trip(c16, t, nullptr, &dec);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(dec.ref_lo, 0x300u);
    EXPECT_EQ(dec.ref_hi, 0x4ffu);
    c16.compress(t.ctx, in, buf.data());
    EXPECT_EQ(bits(0, 16), 4u);
    EXPECT_EQ(bits(16, 16), 3u);
}

TEST(DepthOffset, MakeCodecHonoursOptions) {
    CodecOptions o;
    o.name = "depth_offset";
    auto c = make_codec(o);
    ASSERT_TRUE(c);
    EXPECT_STREQ(c->name(), "depth_offset");
    EXPECT_EQ(static_cast<DepthOffsetCodec*>(c.get())->ref_bits(), 16u);
    o.do_ref_bits = 32;
    o.do_opportunistic = true;
    c = make_codec(o);
    ASSERT_TRUE(c);
    EXPECT_EQ(static_cast<DepthOffsetCodec*>(c.get())->ref_bits(), 32u);
    EXPECT_TRUE(static_cast<DepthOffsetCodec*>(c.get())->opportunistic());
    o.do_ref_bits = 24;
    EXPECT_FALSE(make_codec(o));  // only 16 (Paper I) and 32 (full precision)
}

TEST(DepthOffset, RandomTilesLosslessWithReferenceLineCount) {
    std::mt19937_64 rng(11);
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats)
            for (uint32_t R : {16u, 32u}) {
                DepthOffsetCodec c(R);
                Tile t(f, s);
                int compressed = 0;
                for (int it = 0; it < 300; ++it) {
                    fill_random(t, rng);
                    CompressResult r = round_trip(c, t);
                    const uint32_t want = ref_do_lines(t, R);
                    ASSERT_EQ(r.ok ? r.lines : 0u, want) << format_name(f) << " R" << R << " " << s.w << "x" << s.h << "x" << s.n;
                    if (r.ok) {
                        EXPECT_EQ(r.mode, r.lines);  // mode = line count
                        ++compressed;
                    }
                }
                EXPECT_GT(compressed, 30);  // the generator makes compressible tiles too
            }
}

TEST(DepthOffset, AdversarialTiles) {
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats)
            for (uint32_t R : {16u, 32u}) {
                DepthOffsetCodec c(R);
                Tile t(f, s);
                // All cleared: one line, and no refs to pass on.
                TileSamples dec;
                CompressResult r = round_trip(c, t, nullptr, &dec);
                ASSERT_TRUE(r.ok);
                EXPECT_EQ(r.lines, 1u);
                EXPECT_FALSE(dec.refs_valid);
                // One sample, anywhere in the key range, rest cleared.
                for (uint32_t k : {min_key(f), max_key(f) - 1, (min_key(f) + max_key(f)) / 2}) {
                    std::fill(t.words.begin(), t.words.end(), t.ctx.clear_word);
                    t.words[t.ctx.n / 3] = word_of_key(f, k);
                    r = round_trip(c, t);
                    EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, R));
                    EXPECT_TRUE(r.ok);
                }
                // Max key range: the two extremes alternate; DO needs no residual
                // bits for two values, so it fits wherever a selector bit a sample does.
                for (uint32_t i = 0; i < t.ctx.n; ++i) t.words[i] = word_of_key(f, i & 1 ? max_key(f) - 1 : min_key(f));
                r = round_trip(c, t);
                EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, R));
                // A third value in the middle of the range is 2^(kb-1) from both
                // refs: beyond the 22 bits of 64-sample tiles' widest mode.
                t.words[5] = word_of_key(f, min_key(f) + (max_key(f) - min_key(f)) / 2);
                r = round_trip(c, t);
                EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, R));
                if (key_bits(f) >= 24 && t.ctx.n == 64) {
                    EXPECT_FALSE(r.ok);
                }
            }
}

TEST(DepthOffset, Float32Extremes) {
    // 0, the smallest denormals, 1.0, the largest float below 1, and their complementary forms.
    const float vals[] = {0.0f, std::numeric_limits<float>::denorm_min(), 2 * std::numeric_limits<float>::denorm_min(),
                          std::numeric_limits<float>::min(), 0.5f, std::nextafter(1.0f, 0.0f), 1.0f};
    for (DepthFormat f : {DepthFormat::Float32, DepthFormat::Float32Complementary})
        for (const Shape& s : kShapes)
            for (uint32_t R : {16u, 32u}) {
                DepthOffsetCodec c(R);
                Tile t(f, s);
                std::mt19937 rng(5);
                for (int it = 0; it < 50; ++it) {
                    for (auto& w : t.words) w = encode_depth(f, vals[rng() % 7]);
                    CompressResult r = round_trip(c, t);
                    EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, R));
                }
                // Only 0 and the two smallest denormals: stored words 0, 1, 2, keys
                // at most 2 apart (complementary: word 0 is the clear word, keys
                // ~1, ~2 sit just below the top of the key space). 64-sample
                // tiles: one line (do6) at either ref width, as the 16-bit ref
                // buckets are aligned at both ends of the key space.
                for (uint32_t i = 0; i < t.ctx.n; ++i) t.words[i] = encode_depth(f, vals[i % 3]);
                CompressResult r = round_trip(c, t);
                ASSERT_TRUE(r.ok);
                EXPECT_EQ(r.lines, ref_do_lines(t, R));
                if (t.ctx.n == 64) {
                    EXPECT_EQ(r.lines, 1u);
                }
            }
}

TEST(DepthOffset, SmoothPlanesHandComputedLines) {
    // Unorm24, 8x8x1, plane along x with slope A per pixel: the key spread of
    // the tile is < 8 A (2^24 - 1), and every sample is within half of it of
    // zmin or zmax (up to the 16-bit quantisation of the refs, < 256 each side).
    //   A = 2^-22: spread <= 32      -> do6  (1 line) at both ref widths (C = 0.5 is a 256-aligned key)
    //   A = 2^-14: spread <= 8192    -> needs > 6 bits, <= 13 bits -> do14 (2 lines)
    //   A = 2^-8 : spread <= 2^19    -> > 14 bits, <= 19 bits -> do22 (3 lines)
    //   C = 0, A = 2^-3: depth 0..1 across the tile; samples near 0.5 are
    //                  ~2^23 from both refs -> more than 22 bits -> RAW
    struct Case { float C, A; uint32_t lines; };
    const Case cases[] = {{0.5f, 0x1p-22f, 1}, {0.5f, 0x1p-14f, 2}, {0.5f, 0x1p-8f, 3}, {0.0f, 0x1p-3f, 0}};
    for (uint32_t R : {16u, 32u}) {
        DepthOffsetCodec c(R);
        for (const Case& k : cases) {
            Tile t(DepthFormat::Unorm24, kShapes[0]);
            fill_plane(t, k.C, k.A, 0.0f);
            CompressResult r = round_trip(c, t);
            EXPECT_EQ(r.ok ? r.lines : 0u, k.lines) << "A=" << k.A << " R" << R;
            EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, R));
        }
    }
    // A constant tile shows what 16-bit refs cost in unorm24: key 0x12343f is
    // 63 above its 256-aligned zmin (fits do6), 0x123440 is 64 above it and
    // 191 below zmax = 0x1234ff (needs 7 bits: do14). With 32-bit refs both fit do6.
    for (uint32_t key : {0x12343fu, 0x123440u}) {
        Tile t(DepthFormat::Unorm24, kShapes[0]);
        std::fill(t.words.begin(), t.words.end(), key);
        DepthOffsetCodec c16(16), c32(32);
        EXPECT_EQ(round_trip(c16, t).lines, key == 0x12343fu ? 1u : 2u);
        EXPECT_EQ(round_trip(c32, t).lines, 1u);
    }
    // 256-sample tiles (n = 2L - 2): a plane of key spread <= 32 needs
    // ceil-log of half of it, <= 5 bits at 32-bit refs -> L <= 4; checked
    // against the plain reference at every shape.
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats) {
            Tile t(f, s);
            fill_plane(t, 0.375f, 0x1p-20f, -0x1p-21f);
            DepthOffsetCodec c(32);
            CompressResult r = round_trip(c, t);
            EXPECT_EQ(r.ok ? r.lines : 0u, ref_do_lines(t, 32));
        }
}

TEST(DepthOffset, OpportunisticGrowsRefsFromHints) {
    for (DepthFormat f : kFormats)
        for (uint32_t R : {16u, 32u}) {
            DepthOffsetCodec c(R, true);
            Tile t(f, kShapes[0]);
            // First triangle covers the tile: refs = its HiZ bounds (conservative, wider than the samples).
            fill_plane(t, 0.5f, 0x1p-16f, 0x1p-17f);
            uint32_t lo = 0xffffffffu, hi = 0;
            for (uint32_t w : t.words) lo = std::min(lo, depth_key(f, w)), hi = std::max(hi, depth_key(f, w));
            RefHint h;
            h.tri_valid = true;
            h.tri_covers_tile = true;
            h.tri_lo = lo - 40;
            h.tri_hi = hi + 40;
            TileSamples dec;
            CompressResult r = round_trip(c, t, &h, &dec);
            ASSERT_TRUE(r.ok) << format_name(f);
            ASSERT_TRUE(dec.refs_valid);
            // Decoded refs = the hint's, quantised outward (never the exact min/max).
            EXPECT_LE(dec.ref_lo, h.tri_lo);
            EXPECT_GE(dec.ref_hi, h.tri_hi);
            if (R == 32) {
                EXPECT_EQ(dec.ref_lo, h.tri_lo);
                EXPECT_EQ(dec.ref_hi, h.tri_hi);
            }
            EXPECT_EQ(c.hinted_compresses(), 1u);
            // A second triangle writes part of the tile: refs = [min(prev, tri), max(prev, tri)].
            uint32_t prev_lo = dec.ref_lo, prev_hi = dec.ref_hi;
            int grown = 0;
            for (int step = 0; step < 6; ++step) {
                const uint32_t tk = hi + 100 + uint32_t(step) * 50;  // a farther surface on a few samples
                for (uint32_t i = 0; i < 4; ++i) t.words[i * 7 + uint32_t(step)] = word_of_key(f, tk);
                RefHint g;
                g.prev_valid = true;
                g.prev_lo = prev_lo;
                g.prev_hi = prev_hi;
                g.tri_valid = true;
                g.tri_lo = tk - 10;
                g.tri_hi = tk + 10;
                r = round_trip(c, t, &g, &dec);
                if (!r.ok) break;  // the range grew past the budget: stored RAW, as the paper says
                EXPECT_EQ(r.lines, ref_do_lines(t, R, std::min(prev_lo, g.tri_lo), std::max(prev_hi, g.tri_hi)));
                EXPECT_LE(dec.ref_lo, std::min(prev_lo, g.tri_lo));
                EXPECT_GE(dec.ref_hi, std::max(prev_hi, g.tri_hi));
                EXPECT_LE(dec.ref_lo, prev_lo);  // refs only grow
                EXPECT_GE(dec.ref_hi, prev_hi);
                prev_lo = dec.ref_lo;
                prev_hi = dec.ref_hi;
                ++grown;
            }
            EXPECT_GE(grown, 1) << format_name(f) << " R" << R;
            EXPECT_EQ(c.hint_violations(), 0u);
            // No usable hint (nothing known about the tile): brute force.
            RefHint none;
            DepthOffsetCodec bf(R);
            CompressResult rb = round_trip(bf, t);
            CompressResult ro = round_trip(c, t, &none);
            EXPECT_EQ(ro.ok, rb.ok);
            EXPECT_EQ(ro.lines, rb.lines);
            // A hint that does not bound the samples (an upstream bug) is not trusted: brute force, still lossless.
            RefHint bad;
            bad.tri_valid = bad.tri_covers_tile = true;
            bad.tri_lo = bad.tri_hi = depth_key(f, t.words[0]);
            t.words[1] = word_of_key(f, depth_key(f, t.words[0]) + 3);
            const uint64_t v0 = c.hint_violations();
            rb = round_trip(bf, t);
            ro = round_trip(c, t, &bad);
            EXPECT_EQ(c.hint_violations(), v0 + 1);
            EXPECT_EQ(ro.lines, rb.lines);
        }
}

TEST(DepthOffset, RejectsModeLineMismatchAndCorruptRefs) {
    DepthOffsetCodec c(16);
    Tile t(DepthFormat::Unorm24, kShapes[0]);
    fill_plane(t, 0.5f, 0x1p-14f, 0.0f);
    std::vector<uint8_t> buf(256);
    TileSamples in;
    in.words = t.words.data();
    CompressResult r = c.compress(t.ctx, in, buf.data());
    ASSERT_TRUE(r.ok);
    ASSERT_EQ(r.lines, 2u);
    std::vector<uint32_t> out(t.ctx.n);
    TileSamples o;
    o.words = out.data();
    EXPECT_TRUE(c.decompress(t.ctx, buf.data(), 2, 2, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 3, 2, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 1, 2, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 2, 1, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 2, 0, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 4, 4, o));  // 4 lines is the raw size: no such mode
    // unorm24 refs above 2^24 - 1 do not exist (32-bit refs)
    DepthOffsetCodec c32(32);
    r = c32.compress(t.ctx, in, buf.data());
    ASSERT_TRUE(r.ok);
    buf[3] = 0x01;  // ref A := A + 2^24
    EXPECT_FALSE(c32.decompress(t.ctx, buf.data(), r.lines, r.mode, o));
}

TEST(DepthOffset, DecoderFuzz) {
    for (const Shape& s : {kShapes[0], kShapes[2]})
        for (uint32_t R : {16u, 32u}) {
            DepthOffsetCodec c(R);
            Tile t(DepthFormat::Unorm24, s);
            const uint32_t mm = DepthOffsetCodec::max_mode(t.ctx);
            fuzz_decoder(c, t, 100000, 99 + R, [&](uint32_t lines, uint8_t mode) { return mode >= 1 && mode <= mm && lines == mode; });
        }
}

// ============================ AHAM11 (Paper II) ============================

namespace {

// The codec's integer coordinates (docs/CODECS_SAMPLE.md): X, Y in 1/256
// pixel from the tile's smallest site, T = round(2^20 t).
struct IntSites {
    std::vector<int64_t> X, Y, T;
    explicit IntSites(const Tile& t) {
        int64_t xo = INT64_MAX, yo = INT64_MAX;
        for (const auto& s : t.sites) xo = std::min<int64_t>(xo, std::llround(s.x * 256.0)), yo = std::min<int64_t>(yo, std::llround(s.y * 256.0));
        for (const auto& s : t.sites) {
            X.push_back(std::llround(s.x * 256.0) - xo);
            Y.push_back(std::llround(s.y * 256.0) - yo);
            T.push_back(std::lround(double(s.t) * Aham11Codec::kTScale));
        }
    }
};

uint32_t eq6_lines(uint32_t ns, uint32_t k, uint32_t layers, uint32_t pred_bits) {
    return (ns * k + ns * (layers - 1) + pred_bits + 511) / 512;
}

}  // namespace

TEST(Aham11, Eq6AndResidualWidths) {
    // Eq. 6 with the erratum-free terms: M = ns k, I = ns (nl - 1), P = sum p.
    for (uint32_t ns : {64u, 256u})
        for (uint32_t k = 1; k <= 32; ++k) {
            EXPECT_EQ(Aham11Codec::lines_eq6(ns, k, 0, -1), eq6_lines(ns, k, 1, 128));
            EXPECT_EQ(Aham11Codec::lines_eq6(ns, k, 2, -1), eq6_lines(ns, k, 1, 256));
            EXPECT_EQ(Aham11Codec::lines_eq6(ns, k, 1, 2), eq6_lines(ns, k, 2, 384));
            // the decoder's k = floor((512 N - ns (nl-1) - P) / ns) is at least the k Eq. 6 was given
            const uint32_t N = Aham11Codec::lines_eq6(ns, k, 1, 2);
            EXPECT_GE(Aham11Codec::residual_bits(ns, N, 1, 2), int(std::min(k, 32u)));
        }
    // Paper II §4: one layer, 64 samples, 1 line: k = (512 - 128) / 64 = 6; mode 2: (512 - 256) / 64 = 4.
    EXPECT_EQ(Aham11Codec::residual_bits(64, 1, 0, -1), 6);
    EXPECT_EQ(Aham11Codec::residual_bits(64, 1, 2, -1), 4);
    // two layers, 256 samples, 8 lines: (4096 - 256 - 256) / 256 = 14
    EXPECT_EQ(Aham11Codec::residual_bits(256, 8, 0, 1), 14);
    EXPECT_EQ(Aham11Codec::residual_bits(64, 1, 2, 2), -1);  // predictors alone exceed the line
    // Tile-table mode = Paper II's mode bits 1 | mode bits 2 << 2.
    EXPECT_EQ(Aham11Codec::mode_of(0, -1), 1);
    EXPECT_EQ(Aham11Codec::mode_of(2, -1), 3);
    EXPECT_EQ(Aham11Codec::mode_of(0, 0), 5);
    EXPECT_EQ(Aham11Codec::mode_of(2, 2), 15);
    EXPECT_FALSE(Aham11Codec::valid_mode(4));  // mode bits 1 = 00: cleared tile / DO (composite)
    Aham11Codec c;
    EXPECT_STREQ(c.mode_name(Aham11Codec::mode_of(1, 2)), "aham12");
}

TEST(Aham11, HeaderLayoutIsPaperIIs) {
    for (uint32_t ns : {64u, 256u}) {
        Aham11Header h;
        h.N = ns == 64 ? 3 : 15;
        h.mode_bits1 = 2;
        h.mode_bits2 = 3;
        h.set_bounds(0x12345678u, 0x9abcdef0u, ns);
        const uint64_t w = h.pack(ns);
        const uint32_t nb = ns == 64 ? 2 : 4, zb = ns == 64 ? 29 : 28;
        EXPECT_EQ(nb + 2 + 2 + 2 * zb, 64u);  // the table of §4 fills exactly 64 bits
        EXPECT_EQ(w & ((1u << nb) - 1), h.N);
        EXPECT_EQ((w >> nb) & 3, 2u);
        EXPECT_EQ((w >> (nb + 2)) & 3, 3u);
        EXPECT_EQ((w >> (nb + 4)) & ((1ull << zb) - 1), 0x12345678u >> (32 - zb));
        EXPECT_EQ(w >> (nb + 4 + zb), 0x9abcdef0u >> (32 - zb));
        const Aham11Header u = Aham11Header::unpack(w, ns);
        EXPECT_EQ(u.pack(ns), w);
        EXPECT_LE(u.zmin_key(ns), 0x12345678u);  // conservative both ways
        EXPECT_GE(u.zmax_key(ns), 0x9abcdef0u);
        EXPECT_LT(0x9abcdef0u - 0x12345678u + (1u << (32 - zb + 1)), u.zmax_key(ns) - u.zmin_key(ns) + (2u << (32 - zb)) + 1);
    }
}

TEST(Aham11, ExactPredictorsCompressToHandComputedLines) {
    // Keys built exactly from each predictor on the codec's integer sites:
    // the fit recovers the coefficients, every residual is 0, so k = 1 (the
    // clear code 1 reserved) and Eq. 6 gives N = ceil((ns + P) / 512):
    //   one layer, P = 128: ns = 64 -> 1 line, ns = 256 -> 1 line (384 bits).
    //   two layers, P = 256, index ns: ns = 64 -> 1 (384 bits), ns = 256 -> 2 (768 bits).
    Aham11Codec c;
    for (const Shape& s : kShapes) {
        Tile t(DepthFormat::Unorm32, s);
        IntSites is(t);
        const uint32_t ns = t.ctx.n;
        // A static plane 3X + 5Y: Patch(x,y) with d = 0 (a bilinear term would
        // not be recovered exactly: midpoints of samples are not on the patch).
        for (uint32_t i = 0; i < ns; ++i) t.words[i] = uint32_t(1000000 + 3 * is.X[i] + 5 * is.Y[i]);
        CompressResult r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, 1u);
        EXPECT_STREQ(c.mode_name(r.mode), "aham0");
        // Plane(x,y,t): 3X - 2Y + T (T = 2^20 t: 2^20 keys over the shutter):
        // moving geometry that Patch(x,y) cannot follow.
        for (uint32_t i = 0; i < ns; ++i) t.words[i] = uint32_t(50000000 + 3 * is.X[i] - 2 * is.Y[i] + is.T[i]);
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, 1u);
        EXPECT_STREQ(c.mode_name(r.mode), "aham1");  // mode 2 fits too (same N) but comes later
        // Two surfaces far apart in depth: left half of the pixels and the right half.
        for (uint32_t i = 0; i < ns; ++i) {
            const bool left = (i / s.n) % s.w < uint32_t(s.w / 2);
            t.words[i] = left ? uint32_t(1000000 + 3 * is.X[i]) : uint32_t(3000000000u + 7 * is.Y[i]);
        }
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, ns == 64 ? 1u : 2u);
        EXPECT_STREQ(c.mode_name(r.mode), "aham00");
        // Cleared samples cost nothing more: the clear code is 2^k - 1 = 1.
        for (uint32_t i = 0; i < ns; i += 5) t.words[i] = t.ctx.clear_word;
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, ns == 64 ? 1u : 2u);
        // All cleared: one layer, k = 1, every code the clear code.
        std::fill(t.words.begin(), t.words.end(), t.ctx.clear_word);
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, eq6_lines(ns, 1, 1, 128));
    }
}

TEST(Aham11, SmoothPlanesAndMotionCompress) {
    // Real planes in depth evaluated in fp32 at the sites (as the rasterizer):
    // in unorm24 the predictor misses by a few keys (word rounding, fixed-point
    // slopes), so k <= 3 -> 64 samples: 1 line (k <= 6 fits), 256: <= 2 lines.
    Aham11Codec c;
    for (const Shape& s : kShapes) {
        Tile t(DepthFormat::Unorm24, s);
        fill_plane(t, 0.4f, 0x1p-9f, -0x1p-10f);
        CompressResult r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_LE(r.lines, t.ctx.n == 64 ? 1u : 2u) << s.w << "x" << s.h << "x" << s.n;
        // DO needs more for the same plane: its spread is ~2^15 keys.
        DepthOffsetCodec d(32);
        CompressResult rd = round_trip(d, t);
        EXPECT_TRUE(!rd.ok || rd.lines > r.lines);
        // A translating plane: z(x, y, t) = C + A (x - v t) + B y is linear in t.
        for (uint32_t i = 0; i < t.ctx.n; ++i) {
            const float x = t.sites[i].x - std::floor(t.sites[0].x), y = t.sites[i].y - std::floor(t.sites[0].y);
            t.words[i] = encode_depth(t.ctx.format, 0.3f + 0x1p-9f * (x - 3.0f * t.sites[i].t) + 0x1p-11f * y);
        }
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_LE(r.lines, t.ctx.n == 64 ? 1u : 2u);
        EXPECT_NE(r.mode, Aham11Codec::mode_of(0, -1));  // t matters: not Patch(x,y)
    }
    // Every format: a plane inside one binade of the float formats.
    for (DepthFormat f : kFormats)
        for (const Shape& s : kShapes) {
            Tile t(f, s);
            fill_plane(t, 0.75f, 0x1p-12f, 0x1p-13f);
            CompressResult r = round_trip(c, t);
            EXPECT_TRUE(r.ok) << format_name(f);
        }
}

TEST(Aham11, RandomAndAdversarialTilesLossless) {
    std::mt19937_64 rng(21);
    Aham11Codec c;
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats) {
            Tile t(f, s);
            int ok = 0;
            for (int it = 0; it < 150; ++it) {
                fill_random(t, rng);
                ok += round_trip(c, t).ok;
            }
            EXPECT_GT(ok, 10);
            // max key range, two values: two constant layers
            for (uint32_t i = 0; i < t.ctx.n; ++i) t.words[i] = word_of_key(f, i & 1 ? max_key(f) - 1 : min_key(f));
            CompressResult r = round_trip(c, t);
            ASSERT_TRUE(r.ok);
            EXPECT_EQ(r.lines, eq6_lines(t.ctx.n, 1, 2, 256));
            // one sample
            std::fill(t.words.begin(), t.words.end(), t.ctx.clear_word);
            t.words[t.ctx.n - 1] = word_of_key(f, max_key(f) - 1);
            r = round_trip(c, t);
            ASSERT_TRUE(r.ok);
            EXPECT_EQ(r.lines, eq6_lines(t.ctx.n, 1, 1, 128));
            // float extremes
            if (f == DepthFormat::Float32 || f == DepthFormat::Float32Complementary) {
                const float vals[] = {0.0f, std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::min(),
                                      0.5f, std::nextafter(1.0f, 0.0f), 1.0f};
                for (int k = 0; k < 30; ++k) {
                    for (auto& w : t.words) w = encode_depth(f, vals[rng() % 6]);
                    round_trip(c, t);
                }
            }
        }
    // No sites: AHAM11 cannot predict; it declines instead of guessing.
    Tile t(DepthFormat::Unorm24, kShapes[0]);
    t.ctx.sites = nullptr;
    EXPECT_FALSE(round_trip(c, t).ok);
}

TEST(Aham11, DecoderFuzz) {
    for (const Shape& s : {kShapes[1], kShapes[2]}) {
        Aham11Codec c;
        Tile t(DepthFormat::Float32, s);
        const uint32_t raw = t.ctx.raw_lines();
        fuzz_decoder(c, t, 120000, 5 + s.n, [&](uint32_t lines, uint8_t mode) {
            if (!Aham11Codec::valid_mode(mode) || lines >= raw) return false;
            return Aham11Codec::residual_bits(t.ctx.n, lines, (mode & 3) - 1, (mode >> 2) - 1) >= 1;
        });
    }
}

// ============================ composite ============================

namespace {

// A stand-in function codec: compresses to one line only when given functions
// (checks the composite forwards needs_functions and skips it without fns).
class FakeFunctionCodec : public TileCodec {
public:
    const char* name() const override { return "fake_fn"; }
    bool needs_functions() const override { return true; }
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override {
        CompressResult r;
        if (!in.fns) return r;  // fails cleanly
        ++calls;
        std::memset(out, 0x42, kLineBytes);
        r.ok = ctx.raw_lines() > 1;
        r.mode = 1;
        r.lines = 1;
        return r;
    }
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode, TileSamples& out) override {
        if (mode != 1 || lines != 1 || !out.fns || in[0] != 0x42) return false;
        for (uint32_t i = 0; i < ctx.n; ++i) out.words[i] = ctx.clear_word;
        return true;
    }
    int calls = 0;
};

}  // namespace

TEST(Composite, Aham11DoModeTableIsPaperIIs) {
    auto c = make_codec("aham11_do");
    ASSERT_TRUE(c);
    auto* cc = static_cast<CompositeCodec*>(c.get());
    EXPECT_STREQ(cc->name(), "aham11_do");
    EXPECT_FALSE(cc->needs_functions());
    for (uint8_t m = 1; m < 16; ++m) {
        const auto& s = cc->slot(m);
        if (m == 4) {
            EXPECT_EQ(s.member, 1);  // depth offset, line-indexed
            EXPECT_EQ(s.member_mode, 0);
        } else if (Aham11Codec::valid_mode(m)) {
            EXPECT_EQ(s.member, 0);
            EXPECT_EQ(s.member_mode, m);  // AHAM11's mode bits unchanged
        } else {
            EXPECT_EQ(s.member, -1);  // 8 and 12: mode bits 1 = 00, unused
        }
    }
}

TEST(Composite, KeepsTheFewestLinesLosslessly) {
    std::mt19937_64 rng(31);
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats) {
            auto c = make_codec("aham11_do");
            Aham11Codec a;
            DepthOffsetCodec d(16);
            Tile t(f, s);
            int from_do = 0, from_aham = 0;
            for (int it = 0; it < 120; ++it) {
                if (it % 3 == 0) fill_random(t, rng);
                else fill_plane(t, 0.25f + 0.5f * float(rng() % 1000) / 1000, std::ldexp(1.0f, -int(6 + rng() % 14)),
                                std::ldexp(1.0f, -int(6 + rng() % 14)));
                const CompressResult ra = round_trip(a, t), rd = round_trip(d, t), rc = round_trip(*c, t);
                const uint32_t la = ra.ok ? ra.lines : 99, ld = rd.ok ? rd.lines : 99;
                ASSERT_EQ(rc.ok ? rc.lines : 99u, std::min(la, ld));
                if (rc.ok) {
                    if (la <= ld) {  // ties go to the first member
                        EXPECT_NE(rc.mode, 4);
                        EXPECT_EQ(rc.mode, ra.mode);
                        ++from_aham;
                    } else {
                        EXPECT_EQ(rc.mode, 4);
                        EXPECT_STREQ(c->mode_name(rc.mode), d.mode_name(rd.mode));
                        ++from_do;
                    }
                }
            }
            EXPECT_GT(from_aham, 0);
        }
}

TEST(Composite, MemberBudgetsAndFunctionMembers) {
    // Paper I's combined codec shape: a function codec at 25%, depth offset at 50%.
    std::vector<CompositeMember> ms;
    auto fake = std::make_unique<FakeFunctionCodec>();
    FakeFunctionCodec* fp = fake.get();
    ms.push_back(CompositeMember::with_modes(std::move(fake), {1}, 31, 25));
    ms.push_back(CompositeMember::by_lines(std::make_unique<DepthOffsetCodec>(32), 31, 50));
    CompositeCodec c("combined_test", std::move(ms));
    EXPECT_TRUE(c.needs_functions());
    EXPECT_EQ(c.slot(1).member, 0);
    EXPECT_EQ(c.slot(2).member, 1);
    Tile t(DepthFormat::Unorm24, kShapes[0]);
    DepthOffsetCodec d(32);
    // do6 (1 line) and do14 (2 lines) count; do22 (3 lines = 75%) does not.
    for (float A : {0x1p-22f, 0x1p-14f, 0x1p-8f}) {
        fill_plane(t, 0.5f, A, 0.0f);
        const CompressResult rd = round_trip(d, t);
        const CompressResult rc = round_trip(c, t);  // no functions: the function member is skipped
        EXPECT_EQ(fp->calls, 0);
        if (rd.lines <= 2) {
            ASSERT_TRUE(rc.ok);
            EXPECT_EQ(rc.lines, rd.lines);
            EXPECT_EQ(rc.mode, 2);
        } else {
            EXPECT_FALSE(rc.ok);
        }
    }
    // The depth offset slot rejects a 3-line tile (over its budget) even if it would decode.
    std::vector<uint8_t> buf(256);
    TileSamples in, o;
    in.words = t.words.data();
    std::vector<uint32_t> out(t.ctx.n);
    o.words = out.data();
    const CompressResult r3 = d.compress(t.ctx, in, buf.data());
    ASSERT_EQ(r3.lines, 3u);
    EXPECT_TRUE(d.decompress(t.ctx, buf.data(), 3, 3, o));
    EXPECT_FALSE(c.decompress(t.ctx, buf.data(), 3, 2, o));
    // With functions the function member wins at one line.
    TileFunctions fns;
    in.fns = &fns;
    const CompressResult rf = c.compress(t.ctx, in, buf.data());
    EXPECT_EQ(fp->calls, 1);
    ASSERT_TRUE(rf.ok);
    EXPECT_EQ(rf.mode, 1);
    o.fns = &fns;
    EXPECT_TRUE(c.decompress(t.ctx, buf.data(), rf.lines, rf.mode, o));
    EXPECT_EQ(c.wins(0), 1u);
}

TEST(Composite, RejectsBadModeTables) {
    auto build = [](std::vector<uint8_t> modes, std::vector<uint8_t> cms, uint8_t do_mode) {
        std::vector<CompositeMember> ms;
        CompositeMember a = CompositeMember::with_modes(std::make_unique<Aham11Codec>(), std::move(modes));
        a.composite_modes = std::move(cms);
        ms.push_back(std::move(a));
        CompositeMember d = CompositeMember::by_lines(std::make_unique<DepthOffsetCodec>());
        d.line_indexed_mode = do_mode;
        ms.push_back(std::move(d));
        return CompositeCodec("t", std::move(ms));
    };
    EXPECT_NO_THROW(build({1, 2, 3}, {}, 0));
    EXPECT_THROW(build({1, 2, 3}, {4, 5, 6}, 4), std::invalid_argument);  // mode 4 twice
    std::vector<uint8_t> fifteen;
    for (uint8_t m = 1; m < 16; ++m) fifteen.push_back(m);
    EXPECT_THROW(build(fifteen, {}, 0), std::invalid_argument);  // 16 modes
    EXPECT_THROW(build({0}, {}, 0), std::invalid_argument);
    EXPECT_THROW(build({1, 2}, {3}, 0), std::invalid_argument);
}

TEST(Composite, DecoderFuzz) {
    for (const Shape& s : {kShapes[0], kShapes[2]}) {
        auto c = make_codec("aham11_do");
        Tile t(DepthFormat::Unorm24, s);
        const uint32_t raw = t.ctx.raw_lines();
        fuzz_decoder(*c, t, 110000, 77 + s.n, [&](uint32_t lines, uint8_t mode) {
            if (lines >= raw) return false;
            if (mode == 4) return lines <= DepthOffsetCodec::max_mode(t.ctx);
            return Aham11Codec::valid_mode(mode) &&
                   Aham11Codec::residual_bits(t.ctx.n, lines, (mode & 3) - 1, (mode >> 2) - 1) >= 1;
        });
    }
}

// ============================ anchor encoding ============================

TEST(Anchor, ResidualWidths) {
    // one plane = anchor index + 96 bits; 64 samples, 1 line: (512 - 1 - 102) / 64 = 6
    EXPECT_EQ(AnchorCodec::plane_bits(64), 102u);
    EXPECT_EQ(AnchorCodec::residual_bits(64, 1, 1), 6);
    EXPECT_EQ(AnchorCodec::residual_bits(64, 1, 2), 3);   // (512 - 1 - 204 - 64) / 64
    EXPECT_EQ(AnchorCodec::residual_bits(256, 1, 1), 1);  // (512 - 1 - 104) / 256
    EXPECT_EQ(AnchorCodec::residual_bits(256, 1, 2), -1);
    EXPECT_EQ(AnchorCodec::residual_bits(256, 2, 2), 2);  // (1024 - 1 - 208 - 256) / 256
    EXPECT_EQ(AnchorCodec::residual_bits(256, 15, 1), 29);
    auto c = make_codec("anchor");
    ASSERT_TRUE(c);
    EXPECT_STREQ(c->name(), "anchor");
}

TEST(Anchor, PlanesCompressToHandComputedLines) {
    AnchorCodec c;
    for (const Shape& s : kShapes) {
        Tile t(DepthFormat::Unorm32, s);
        const uint32_t ns = t.ctx.n;
        // Keys exactly linear on the 1/256 grid (3 per x step, 5 per y step):
        // the deltas to the neighbours (256 steps away) are exact, e = 0, k = 1:
        // one line at 64 and at 256 samples (k = 6 and 1 available).
        auto X = [&](uint32_t i) { return int64_t(std::llround(t.sites[i].x * 256.0)); };
        auto Y = [&](uint32_t i) { return int64_t(std::llround(t.sites[i].y * 256.0)); };
        for (uint32_t i = 0; i < ns; ++i) t.words[i] = uint32_t(1000000 + 3 * X(i) + 5 * Y(i));
        CompressResult r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, 1u);
        // Two surfaces (left / right half of the pixels): two planes, e = 0,
        // k = 1: 64 samples: 1 line (3 bits left), 256: 2 lines (2 bits).
        for (uint32_t i = 0; i < ns; ++i) {
            const bool left = (i / s.n) % s.w < uint32_t(s.w / 2);
            t.words[i] = left ? uint32_t(1000000 + 3 * X(i)) : uint32_t(3000000000u + 7 * Y(i));
        }
        r = round_trip(c, t);
        ASSERT_TRUE(r.ok);
        EXPECT_EQ(r.lines, ns == 64 ? 1u : 2u);
        // Real fp32 planes in unorm24: a few keys of error.
        Tile u(DepthFormat::Unorm24, s);
        fill_plane(u, 0.4f, 0x1p-9f, -0x1p-10f);
        r = round_trip(c, u);
        ASSERT_TRUE(r.ok);
        EXPECT_LE(r.lines, ns == 64 ? 1u : 2u);
        // Without sites the pixel centres are used: a 1-slot plane is still linear.
        if (s.n == 1) {
            u.ctx.sites = nullptr;
            r = round_trip(c, u);
            ASSERT_TRUE(r.ok);
            EXPECT_LE(r.lines, ns == 64 ? 1u : 2u);
        }
    }
}

TEST(Anchor, RandomAdversarialAndFloatTilesLossless) {
    std::mt19937_64 rng(41);
    AnchorCodec c;
    const float vals[] = {0.0f, std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::min(), 0.5f,
                          std::nextafter(1.0f, 0.0f), 1.0f};
    for (const Shape& s : kShapes)
        for (DepthFormat f : kFormats) {
            Tile t(f, s);
            int ok = 0;
            for (int it = 0; it < 150; ++it) {
                fill_random(t, rng);
                ok += round_trip(c, t).ok;
            }
            EXPECT_GT(ok, 10);
            std::fill(t.words.begin(), t.words.end(), t.ctx.clear_word);
            CompressResult r = round_trip(c, t);
            ASSERT_TRUE(r.ok);
            EXPECT_EQ(r.lines, 1u);  // all cleared
            t.words[3] = word_of_key(f, max_key(f) - 1);
            EXPECT_EQ(round_trip(c, t).lines, 1u);  // one sample
            for (uint32_t i = 0; i < t.ctx.n; ++i) t.words[i] = word_of_key(f, i & 1 ? max_key(f) - 1 : min_key(f));
            round_trip(c, t);
            for (int k = 0; k < 20; ++k) {
                for (auto& w : t.words) w = encode_depth(f, vals[rng() % 6]);
                round_trip(c, t);
            }
        }
}

TEST(Anchor, DecoderFuzz) {
    for (const Shape& s : {kShapes[0], kShapes[2]}) {
        AnchorCodec c;
        Tile t(DepthFormat::Unorm16, s);
        const uint32_t mm = AnchorCodec::max_mode(t.ctx);
        fuzz_decoder(c, t, 110000, 3 + s.n, [&](uint32_t lines, uint8_t mode) { return mode >= 1 && mode <= mm && lines == mode; });
    }
}
