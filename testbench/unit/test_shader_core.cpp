// Fragment shader rules of thesis §3.2.4 / Fig. 13 (rtl_models/shader_core.h),
// each written from the thesis text, and the shader program's functions
// against plain per-sample computations:
//  - which path (early / late Z) and which HiZ actions each property allows;
//  - the HiZ updates stay conservative when covered samples may be discarded
//    or take any depth (brute force over random tiles), and the naive update
//    (trusting full coverage) is shown to break it;
//  - discard by rate and by alpha texel, depth output, shade_tile.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "rtl_models/shader_core.h"

using namespace stochz;

namespace {

ShaderState with_depth_output() { ShaderState s; s.depth_output = true; return s; }
ShaderState with_side_effects() { ShaderState s; s.side_effects = true; return s; }
ShaderState with_discard(double r) { ShaderState s; s.discard_rate = r; return s; }

constexpr CompareFunc kAll[] = {CompareFunc::Never, CompareFunc::Less, CompareFunc::Equal, CompareFunc::LessEqual,
                                CompareFunc::Greater, CompareFunc::NotEqual, CompareFunc::GreaterEqual,
                                CompareFunc::Always};

}  // namespace

// "if *any* of them is true, early depth testing must be disabled"
TEST(ShaderRules, AnyPropertyDisablesEarlyDepthTest) {
    EXPECT_TRUE(hiz_rules(ShaderState{}).early_z);
    EXPECT_FALSE(hiz_rules(with_depth_output()).early_z);
    EXPECT_FALSE(hiz_rules(with_side_effects()).early_z);
    EXPECT_FALSE(hiz_rules(with_discard(0.25)).early_z);
    ShaderState alpha;
    alpha.alpha = std::make_shared<AlphaMask>();
    EXPECT_TRUE(alpha.may_discard());
    EXPECT_FALSE(hiz_rules(alpha).early_z);
    ShaderState costly;
    costly.shading_cycles = 100;  // cost alone changes nothing
    EXPECT_TRUE(hiz_rules(costly).early_z);
    EXPECT_FALSE(with_discard(0.0).may_discard());
}

// Plain: everything allowed (the existing HiZ behaviour, unchanged).
TEST(ShaderRules, PlainKeepsEveryHizAction) {
    const HizRules r = hiz_rules(ShaderState{});
    EXPECT_TRUE(r.cull_allowed && r.pass_allowed && r.triangle_bounds && r.full_cover_update);
    for (CoarseDecision d : {CoarseDecision::Cull, CoarseDecision::Pass, CoarseDecision::Ambiguous})
        EXPECT_EQ(legal_decision(r, d), d);
    const HizTileView v = hiz_view(r, DepthFormat::Unorm24, 100, 200, true);
    EXPECT_EQ(v.zmin_key, 100u);
    EXPECT_EQ(v.zmax_key, 200u);
    EXPECT_TRUE(v.full);
}

// "The HiZ unit has no way of knowing what the depth will be for a given
// sample and must assume that it could be any value."
TEST(ShaderRules, DepthOutputAssumesAnyValue) {
    const HizRules r = hiz_rules(with_depth_output());
    EXPECT_FALSE(r.cull_allowed);
    EXPECT_FALSE(r.pass_allowed);
    EXPECT_FALSE(r.triangle_bounds);
    EXPECT_EQ(legal_decision(r, CoarseDecision::Cull), CoarseDecision::Ambiguous);
    EXPECT_EQ(legal_decision(r, CoarseDecision::Pass), CoarseDecision::Ambiguous);
    for (DepthFormat f : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Float32,
                          DepthFormat::Float32Complementary}) {
        const HizTileView v = hiz_view(r, f, 1000, 2000, true);
        // The update bounds are the whole [0, 1] range of the format.
        const uint32_t k0 = depth_key(f, encode_depth(f, 0.0f)), k1 = depth_key(f, encode_depth(f, 1.0f));
        EXPECT_EQ(v.zmin_key, std::min(k0, k1)) << format_name(f);
        EXPECT_EQ(v.zmax_key, std::max(k0, k1)) << format_name(f);
        EXPECT_TRUE(v.full);  // coverage is still known without discard
    }
    EXPECT_EQ(hiz_view(r, DepthFormat::Unorm24, 5, 6, false).zmax_key, 0xffffffu);
}

// "The coarse fail test must therefore be disabled ... and the depth test must
// be performed after the fragment shader."
TEST(ShaderRules, SideEffectsDisableOnlyTheFailTest) {
    const HizRules r = hiz_rules(with_side_effects());
    EXPECT_FALSE(r.cull_allowed);
    EXPECT_TRUE(r.pass_allowed);
    EXPECT_TRUE(r.triangle_bounds);
    EXPECT_TRUE(r.full_cover_update);
    EXPECT_EQ(legal_decision(r, CoarseDecision::Cull), CoarseDecision::Ambiguous);
    EXPECT_EQ(legal_decision(r, CoarseDecision::Pass), CoarseDecision::Pass);
}

// "each sample can have either the interpolated depth *or* ... it retains its
// previous value": tests stay (they hold for every subset), full coverage does not.
TEST(ShaderRules, DiscardKeepsTestsDropsFullCoverage) {
    const HizRules r = hiz_rules(with_discard(0.5));
    EXPECT_TRUE(r.cull_allowed);
    EXPECT_TRUE(r.pass_allowed);
    EXPECT_TRUE(r.triangle_bounds);
    EXPECT_FALSE(r.full_cover_update);
    const HizTileView v = hiz_view(r, DepthFormat::Unorm24, 100, 200, true);
    EXPECT_FALSE(v.full);
    EXPECT_EQ(v.zmin_key, 100u);
    EXPECT_EQ(v.zmax_key, 200u);
}

// Worked example: tile [zmin, zmax] = [300, 900], a triangle at [100, 200]
// covering the whole tile with Less. Plain: zmax drops to 200. With discard a
// sample at 900 may survive, so the update may only lower zmin.
TEST(ShaderRules, ForwardUpdateWorkedExample) {
    CoarseEntry plain{300, 900}, disc{300, 900};
    HizTileView vp = hiz_view(hiz_rules(ShaderState{}), DepthFormat::Unorm24, 100, 200, true);
    HizTileView vd = hiz_view(hiz_rules(with_discard(0.5)), DepthFormat::Unorm24, 100, 200, true);
    forward_update(CompareFunc::Less, true, plain, vp.zmin_key, vp.zmax_key, vp.full);
    forward_update(CompareFunc::Less, true, disc, vd.zmin_key, vd.zmax_key, vd.full);
    EXPECT_EQ(plain.zmin_key, 100u);
    EXPECT_EQ(plain.zmax_key, 200u);
    EXPECT_EQ(disc.zmin_key, 100u);
    EXPECT_EQ(disc.zmax_key, 900u);
}

namespace {
// Brute force: random tile contents, a random triangle with per-sample keys in
// [lo, hi] covering a random subset, each covered sample discarded with
// probability 1/2 (or outputting a random depth), then the exact per-sample
// result; the updated coarse state must bound it. Returns violations.
struct Trial {
    std::vector<uint32_t> before, after;
    std::vector<bool> covered;
    uint32_t lo, hi;
    bool full;
};

Trial make_trial(std::mt19937& rng, int n, CompareFunc f, bool discard, bool depth_output, bool full) {
    Trial t;
    std::uniform_int_distribution<uint32_t> key(0, 1000);
    t.before.resize(size_t(n));
    for (auto& k : t.before) k = key(rng);
    uint32_t a = key(rng), b = key(rng);
    t.lo = std::min(a, b);
    t.hi = std::max(a, b);
    std::uniform_int_distribution<uint32_t> in(t.lo, t.hi);
    t.covered.resize(size_t(n));
    t.full = true;
    for (int i = 0; i < n; ++i) {
        t.covered[size_t(i)] = full || (rng() & 1);
        t.full = t.full && t.covered[size_t(i)];
    }
    t.after = t.before;
    for (int i = 0; i < n; ++i) {
        if (!t.covered[size_t(i)]) continue;
        if (discard && (rng() & 1)) continue;
        uint32_t k = depth_output ? uint32_t(rng() % 0x1000000u) : in(rng);  // unorm24 keys
        if (depth_compare(f, k, t.before[size_t(i)])) t.after[size_t(i)] = k;
    }
    return t;
}
}  // namespace

TEST(ShaderRules, ForwardUpdateConservativeUnderDiscardAndDepthOutput) {
    std::mt19937 rng(7);
    uint64_t naive_broken = 0;
    for (int it = 0; it < 20000; ++it) {
        const CompareFunc f = kAll[it % 8];
        const bool discard = (it / 8) % 2, dout = (it / 16) % 2;
        if (!discard && !dout) continue;
        ShaderState sh;
        sh.discard_rate = discard ? 0.5 : 0.0;
        sh.depth_output = dout;
        Trial t = make_trial(rng, 16, f, discard, dout, (it / 32) % 2);
        CoarseEntry e{*std::min_element(t.before.begin(), t.before.end()),
                      *std::max_element(t.before.begin(), t.before.end())};
        CoarseEntry naive = e;
        const HizTileView v = hiz_view(hiz_rules(sh), DepthFormat::Unorm24, t.lo, t.hi, t.full);
        forward_update(f, true, e, v.zmin_key, v.zmax_key, v.full);
        forward_update(f, true, naive, t.lo, t.hi, t.full);
        for (uint32_t k : t.after) {
            ASSERT_LE(e.zmin_key, k) << compare_name(f) << " it " << it;
            ASSERT_GE(e.zmax_key, k) << compare_name(f) << " it " << it;
            if (k < naive.zmin_key || k > naive.zmax_key) ++naive_broken;
        }
    }
    EXPECT_GT(naive_broken, 0u) << "the naive update never broke: test vacuous";
}

TEST(ShaderRules, ZmaskUpdateConservativeUnderDiscard) {
    std::mt19937 rng(11);
    uint64_t naive_broken = 0, checked = 0;
    const HizRules rd = hiz_rules(with_discard(0.5));
    for (int it = 0; it < 20000; ++it) {
        const CompareFunc f = kAll[it % 8];
        const int N = 16, L = 2 + (it / 8) % 3;
        Trial t = make_trial(rng, N, f, true, false, (it / 24) % 2);
        // An entry that bounds `before`: random layers, each sample's layer bound raised to it.
        ZMaskEntry e = ZMaskEntry::cleared(N, L, 0, (it / 48) % 2 ? ZDirection::Greater : ZDirection::Less);
        for (int s = 0; s < N; ++s) e.set_layer(s, int(rng() % uint32_t(L)));
        const bool less = e.dir == ZDirection::Less;
        e.single = less ? UINT32_MAX : 0;
        for (int i = 0; i < L; ++i) e.layer[i] = less ? 0 : UINT32_MAX;
        for (int s = 0; s < N; ++s) {
            const uint32_t k = t.before[size_t(s)];
            int i = e.layer_of(s);
            if (less) { e.single = std::min(e.single, k); e.layer[i] = std::max(e.layer[i], k); }
            else { e.single = std::max(e.single, k); e.layer[i] = std::min(e.layer[i], k); }
        }
        for (int i = 0; i < L; ++i)  // empty layers: any value that keeps the invariant
            if (e.layer_mask(i).none()) e.layer[i] = 500;
        ZMaskSamples cov;
        for (int s = 0; s < N; ++s)
            if (t.covered[size_t(s)]) cov.set(size_t(s));
        ZMaskEntry u = e, naive = e;
        zmask_update_rules(rd, f, true, u, cov, t.lo, t.hi);
        zmask_update(f, true, naive, cov, t.lo, t.hi);
        for (int s = 0; s < N; ++s) {
            const uint32_t k = t.after[size_t(s)];
            ++checked;
            ASSERT_LE(u.lower_bound(s), k) << compare_name(f) << " it " << it << " s " << s;
            ASSERT_GE(u.upper_bound(s), k) << compare_name(f) << " it " << it << " s " << s;
            if (k < naive.lower_bound(s) || k > naive.upper_bound(s)) ++naive_broken;
        }
    }
    EXPECT_GT(checked, 0u);
    EXPECT_GT(naive_broken, 0u) << "zmask_update with the pre-discard coverage never broke: test vacuous";
}

// Without discard the rules' ZMASK update is exactly zmask_update.
TEST(ShaderRules, ZmaskUpdateUnchangedWithoutDiscard) {
    std::mt19937 rng(3);
    for (int it = 0; it < 2000; ++it) {
        ZMaskEntry e = ZMaskEntry::cleared(32, 3, 900);
        ZMaskSamples cov;
        for (int s = 0; s < 32; ++s)
            if (rng() & 1) cov.set(size_t(s));
        uint32_t lo = rng() % 1000, hi = lo + rng() % 100;
        ZMaskEntry a = e, b = e;
        zmask_update(kAll[it % 8], true, a, cov, lo, hi);
        zmask_update_rules(hiz_rules(with_side_effects()), kAll[it % 8], true, b, cov, lo, hi);
        uint8_t ba[64], bb[64];
        zmask_store(a, ba);
        zmask_store(b, bb);
        ASSERT_EQ(0, std::memcmp(ba, bb, zmask_entry_bytes(32, 3)));
    }
}

// ---- the shader program's functions --------------------------------------

TEST(ShaderProgram, DiscardRateEndsAndFrequency) {
    SamplePattern pat(4, 1);
    uint64_t n = 0, hits = 0;
    for (int py = 0; py < 128; ++py)
        for (int px = 0; px < 128; ++px)
            for (int s = 0; s < 4; ++s) {
                EXPECT_FALSE(shader_discards(with_discard(0.0), 3, px, py, s, pat));
                ASSERT_TRUE(shader_discards(with_discard(1.0), 3, px, py, s, pat));
                hits += shader_discards(with_discard(0.3), 3, px, py, s, pat);
                ++n;
                // Deterministic and equal to the documented hash rule.
                ASSERT_EQ(shader_discards(with_discard(0.3), 3, px, py, s, pat),
                          shader_hash24(3, px, py, s, 0x64697363u) < uint32_t(std::llround(0.3 * (1 << 24))));
            }
    const double rate = double(hits) / double(n);
    EXPECT_NEAR(rate, 0.3, 0.01);  // 65536 samples: sigma 0.0018
    // Different draws discard different samples.
    int differ = 0;
    for (int px = 0; px < 256; ++px)
        differ += shader_discards(with_discard(0.5), 1, px, 0, 0, pat) != shader_discards(with_discard(0.5), 2, px, 0, 0, pat);
    EXPECT_GT(differ, 64);
}

// Alpha texel by hand: a 4 x 2 mask, 2 pixels a texel (step 512), offset (-1.5, 0.25) px.
TEST(ShaderProgram, AlphaTexelByHand) {
    auto m = std::make_shared<AlphaMask>();
    m->width = 4;
    m->height = 2;
    m->alpha = {255, 0, 127, 128,   // row 0
                0, 255, 255, 0};    // row 1
    ShaderState s;
    s.alpha = m;
    s.alpha_step = 512;
    s.alpha_offset_set = true;
    s.alpha_offset_x = -384;  // -1.5 px
    s.alpha_offset_y = 64;    // 0.25 px
    int tx, ty;
    // X = 0: floor(-384 / 512) = -1 -> 3 (mod 4); Y = 0: floor(64 / 512) = 0.
    alpha_texel(s, 0, 0, 0, tx, ty);
    EXPECT_EQ(tx, 3);
    EXPECT_EQ(ty, 0);
    // X = 5.5 px = 1408: floor(1024 / 512) = 2; Y = 1.75 px = 448: floor(512 / 512) = 1.
    alpha_texel(s, 0, 1408, 448, tx, ty);
    EXPECT_EQ(tx, 2);
    EXPECT_EQ(ty, 1);
    // Y = 3.75 px = 960: floor(1024 / 512) = 2 -> 0 (mod 2).
    alpha_texel(s, 9, 1408, 960, tx, ty);
    EXPECT_EQ(tx, 2);
    EXPECT_EQ(ty, 0);
    // alpha < 0.5 discards: 127 discards, 128 does not.
    SamplePattern pat(1, 1);
    const int sx = pat.sub_x(0), sy = pat.sub_y(0);
    for (int py = 0; py < 8; ++py)
        for (int px = 0; px < 16; ++px) {
            alpha_texel(s, 0, int64_t(px) * 256 + sx, int64_t(py) * 256 + sy, tx, ty);
            EXPECT_EQ(shader_discards(s, 0, px, py, 0, pat), m->at(tx, ty) < 128) << px << "," << py;
        }
    // Without an explicit offset the draw index picks one: draws differ.
    s.alpha_offset_set = false;
    int differ = 0;
    for (int px = 0; px < 64; ++px) {
        int a, b, c, d;
        alpha_texel(s, 1, px * 256, 0, a, b);
        alpha_texel(s, 2, px * 256, 0, c, d);
        differ += a != c || b != d;
    }
    EXPECT_GT(differ, 0);
}

TEST(ShaderProgram, DepthOutputFormula) {
    ShaderState s = with_depth_output();
    s.depth_offset = 0.125;
    const DepthFormat f = DepthFormat::Unorm24;
    const uint32_t w = encode_depth(f, 0.5f);
    EXPECT_EQ(shader_depth_output(s, f, w, 0, 3, 4, 1), encode_depth(f, float(decode_depth(f, w) + 0.125)));
    s.depth_offset = 1.0;  // clamps to the far plane
    EXPECT_EQ(shader_depth_output(s, f, w, 0, 3, 4, 1), encode_depth(f, 1.0f));
    s.depth_offset = -1.0;
    EXPECT_EQ(shader_depth_output(s, f, w, 0, 3, 4, 1), encode_depth(f, 0.0f));
    // Complementary stores 1 - d: a positive offset moves the sample farther (smaller stored value).
    const DepthFormat c = DepthFormat::Float32Complementary;
    s.depth_offset = 0.25;
    const uint32_t wc = encode_depth(c, 0.5f);  // d = 0.5
    EXPECT_EQ(shader_depth_output(s, c, wc, 0, 0, 0, 0), encode_depth(c, float(1.0 - (decode_depth(c, wc) + 0.25))));
    EXPECT_NEAR(decode_depth(c, shader_depth_output(s, c, wc, 0, 0, 0, 0)), 0.75, 1e-7);
    // Jitter: |d' - d - offset| <= jitter, both signs, deterministic.
    s.depth_offset = 0.0;
    s.depth_jitter = 0.01;
    int above = 0, below = 0;
    for (int px = 0; px < 1000; ++px) {
        const uint32_t o = shader_depth_output(s, DepthFormat::Float32, encode_depth(DepthFormat::Float32, 0.5f), 4, px, 0, 0);
        const double d = decode_depth(DepthFormat::Float32, o);
        ASSERT_LE(std::abs(d - 0.5), 0.01 + 1e-7);
        above += d > 0.5;
        below += d < 0.5;
        ASSERT_EQ(o, shader_depth_output(s, DepthFormat::Float32, encode_depth(DepthFormat::Float32, 0.5f), 4, px, 0, 0));
    }
    EXPECT_GT(above, 400);
    EXPECT_GT(below, 400);
}

// shade_tile against a per-sample loop over the tile.
TEST(ShaderProgram, ShadeTileMatchesPerSampleLoop) {
    TileGeometry g;
    g.width = 64; g.height = 48; g.spp = 4; g.tile_w = 8; g.tile_h = 8;
    SamplePattern pat(4, 5);
    g.init_groups(pat);
    ClipTriangle t;
    const glm::vec3 v[3] = {{-0.9f, -0.8f, 0.3f}, {0.8f, -0.7f, 0.6f}, {-0.2f, 0.9f, 0.45f}};
    for (int i = 0; i < 3; ++i) t.open[i] = t.close[i] = glm::vec4(v[i], 1.0f);
    RenderState rs;
    rs.cull = CullMode::None;
    t.flags = rs.flags();
    t.draw = 7;
    TriangleSetup setup;
    ASSERT_EQ(setup_triangle(t, g, DepthFormat::Unorm24, setup), SetupResult::Ok);
    ShaderState s = with_discard(0.4);
    s.depth_output = true;
    s.depth_jitter = 0.05;
    std::vector<uint32_t> words(size_t(g.samples_per_tile()));
    int tiles = 0, total_shaded = 0, total_disc = 0;
    for (int ty = 0; ty < g.tiles_y(); ++ty)
        for (int tx = 0; tx < g.tiles_x(); ++tx) {
            TileCoverage cov, out;
            if (!rasterize_tile(setup, pat, g, DepthFormat::Unorm24, tx, ty, cov)) continue;
            ++tiles;
            ShadeResult r = shade_tile(s, setup, cov, pat, g, DepthFormat::Unorm24, out, words.data());
            int shaded = 0, disc = 0, kept = 0;
            uint32_t lo = UINT32_MAX, hi = 0;
            for (int idx = 0; idx < g.samples_per_tile(); ++idx) {
                if (!cov.mask.test(idx)) { ASSERT_FALSE(out.mask.test(idx)); continue; }
                ++shaded;
                const int px = tx * 8 + (idx / 4) % 8, py = ty * 8 + (idx / 4) / 8, i = g.member(0, idx % 4);
                const bool d = shader_discards(s, 7, px, py, i, pat);
                ASSERT_EQ(out.mask.test(idx), !d);
                if (d) { ++disc; continue; }
                ++kept;
                const uint32_t w = shader_depth_output(
                    s, DepthFormat::Unorm24, triangle_sample_word(setup, pat, DepthFormat::Unorm24, px, py, i), 7, px, py, i);
                ASSERT_EQ(words[size_t(idx)], w);
                lo = std::min(lo, depth_key(DepthFormat::Unorm24, w));
                hi = std::max(hi, depth_key(DepthFormat::Unorm24, w));
            }
            EXPECT_EQ(r.shaded, shaded);
            EXPECT_EQ(r.discarded, disc);
            EXPECT_EQ(out.covered, kept);
            EXPECT_EQ(out.full, cov.full && disc == 0);
            if (kept) {
                EXPECT_EQ(out.zmin_key, lo);
                EXPECT_EQ(out.zmax_key, hi);
            }
            total_shaded += shaded;
            total_disc += disc;
        }
    EXPECT_GT(tiles, 10);
    EXPECT_GT(total_disc, 0);
    EXPECT_LT(total_disc, total_shaded);
}

TEST(ShaderProgram, ShadingCycles) {
    EXPECT_EQ(shading_cycles(0, 4, 32), 0u);
    EXPECT_EQ(shading_cycles(1, 1, 32), 1u);
    EXPECT_EQ(shading_cycles(64, 1, 32), 2u);
    EXPECT_EQ(shading_cycles(65, 1, 32), 3u);
    EXPECT_EQ(shading_cycles(10, 4, 16), 3u);  // 40 lane cycles on 16 lanes
}
