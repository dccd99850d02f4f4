// ZMASK (Paper IV §4, Listings 1-4) against a brute-force per-sample depth
// buffer: after every triangle every stored key must lie within its layer's
// bounds, and every per-sample coarse verdict must agree with the exact test.
// Also: ZMASK culls at least what FORWARD (hiz_core.h) culls, Listing 4's
// prose merge rule, and the PACKED ZMASK 4e11m format's conservative rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "rtl_models/depth_format.h"
#include "rtl_models/hiz_core.h"
#include "rtl_models/hiz_zmask.h"

using namespace stochz;

namespace {

ZMaskSamples range_mask(int from, int to) {  // [from, to)
    ZMaskSamples m;
    for (int s = from; s < to; ++s) m.set(s);
    return m;
}

enum class Family { Less, Greater, Mixed };

CompareFunc pick_func(std::mt19937& rng, Family fam) {
    static const CompareFunc less[] = {CompareFunc::Less, CompareFunc::LessEqual};
    static const CompareFunc greater[] = {CompareFunc::Greater, CompareFunc::GreaterEqual};
    static const CompareFunc other[] = {CompareFunc::Always, CompareFunc::Equal,
                                        CompareFunc::NotEqual, CompareFunc::Never};
    uint32_t r = rng() % 20;
    if (r == 0) return other[rng() % 4];
    if (fam == Family::Less) return less[rng() % 2];
    if (fam == Family::Greater) return greater[rng() % 2];
    return (rng() & 1) ? less[rng() % 2] : greater[rng() % 2];
}

ZMaskSamples random_cover(std::mt19937& rng, int n) {
    ZMaskSamples m;
    switch (rng() % 5) {
        case 0: return range_mask(0, n);  // full
        case 1: {  // contiguous run (edge of a triangle)
            int a = int(rng() % n), b = a + 1 + int(rng() % (n - a));
            return range_mask(a, b);
        }
        case 2: return m;  // empty
        default: {
            uint32_t density = 1 + rng() % 7;
            for (int s = 0; s < n; ++s) m[s] = rng() % 8 < density;
            return m;
        }
    }
}

struct Stats {
    long zmask_culled_samples = 0, forward_culled_samples = 0;
    long zmask_culled_tiles = 0, forward_culled_tiles = 0;
};

struct SimOptions {
    Family fam = Family::Less;
    int n = 32, layers = 2;
    uint32_t key_range = 256;  // keys in [0, key_range)
    bool feedback = false;
    bool quantize = false;  // PACKED precision after every update (key_range must fit f)
    DepthFormat format = DepthFormat::Unorm16;
    bool compare_forward = false;
};

void check_bounds(const ZMaskEntry& e, const std::vector<uint32_t>& buf, int step) {
    for (int s = 0; s < e.n_samples; ++s) {
        ASSERT_LE(e.lower_bound(s), buf[s]) << "step " << step << " sample " << s;
        ASSERT_LE(buf[s], e.upper_bound(s)) << "step " << step << " sample " << s;
    }
}

void run_sequence(std::mt19937& rng, const SimOptions& o, int steps, Stats& st) {
    const int n = o.n;
    const uint32_t clear = (o.fam == Family::Greater) ? 0 : o.key_range - 1;
    const ZDirection dir0 = o.fam == Family::Greater ? ZDirection::Greater : ZDirection::Less;
    ZMaskEntry e = ZMaskEntry::cleared(n, o.layers, clear, dir0);
    CoarseEntry fwd{clear, clear};
    std::vector<uint32_t> buf(n, clear), z(n);
    for (int step = 0; step < steps; ++step) {
        CompareFunc f = pick_func(rng, o.fam);
        bool write = rng() % 6 != 0;
        ZMaskSamples cov = random_cover(rng, n);
        uint32_t lo = rng() % o.key_range;
        uint32_t hi = uint32_t(std::min<uint64_t>(o.key_range - 1, uint64_t(lo) + rng() % (o.key_range / 4 + 1)));
        uint32_t zlo = UINT32_MAX, zhi = 0;
        for (int s = 0; s < n; ++s) {
            z[s] = lo + rng() % (hi - lo + 1);
            if (cov[s]) { zlo = std::min(zlo, z[s]); zhi = std::max(zhi, z[s]); }
        }
        if (rng() & 1 && cov.any()) { lo = zlo; hi = zhi; }  // tight or loose tri bounds

        ZMaskTestResult r = zmask_coarse_test(f, e, cov, lo, hi);
        CoarseDecision nomask = zmask_coarse_test_nomask(f, e, lo, hi);
        ASSERT_TRUE((r.pass & r.fail).none());
        ASSERT_TRUE((r.pass & r.ambiguous).none());
        ASSERT_TRUE((r.fail & r.ambiguous).none());
        ASSERT_EQ(r.pass | r.fail | r.ambiguous, cov & e.valid());
        bool all_fail = true, all_pass = true;
        for (int s = 0; s < n; ++s) {
            if (!cov[s]) continue;
            bool pass = depth_compare(f, z[s], buf[s]);
            if (r.fail[s]) { ASSERT_FALSE(pass) << "step " << step << " proven fail passes"; }
            if (r.pass[s]) { ASSERT_TRUE(pass) << "step " << step << " proven pass fails"; }
            all_fail &= !pass;
            all_pass &= pass;
        }
        if (nomask == CoarseDecision::Cull) { ASSERT_TRUE(all_fail) << "step " << step; }
        if (nomask == CoarseDecision::Pass) { ASSERT_TRUE(all_pass) << "step " << step; }
        // Listing 2 never culls what Listing 1 does not (it is coarser).
        if (nomask == CoarseDecision::Cull) { ASSERT_EQ(r.decision, CoarseDecision::Cull); }

        if (o.compare_forward && cov.any()) {
            CoarseDecision fd = coarse_test(f, fwd, lo, hi);
            if (fd == CoarseDecision::Cull) {
                st.forward_culled_samples += long(cov.count());
                ++st.forward_culled_tiles;
            }
            st.zmask_culled_samples += long(r.fail.count());
            if (r.decision == CoarseDecision::Cull) ++st.zmask_culled_tiles;
            if (fd == CoarseDecision::Cull) {
                ASSERT_EQ(r.decision, CoarseDecision::Cull) << "step " << step;
            }
            if (fd != CoarseDecision::Cull)
                forward_update(f, write, fwd, lo, hi, cov == e.valid());
        }

        // Per-sample depth test (skipping proven fails changes nothing).
        for (int s = 0; s < n; ++s)
            if (cov[s] && write && depth_compare(f, z[s], buf[s])) buf[s] = z[s];

        // Update; the paper skips it for fully culled tiles, we do it half the time.
        if (r.decision != CoarseDecision::Cull || (rng() & 1))
            zmask_update(f, write, e, cov, lo, hi);
        check_bounds(e, buf, step);
        if (::testing::Test::HasFatalFailure()) return;

        if (o.feedback && rng() % 4 == 0) {
            ZMaskFeedback fb = zmask_exact_feedback(e, buf.data());
            ASSERT_TRUE(zmask_apply_feedback(e, fb));
            check_bounds(e, buf, step);
            if (::testing::Test::HasFatalFailure()) return;
        }
        if (o.quantize) {
            zmask_quantize_packed(o.format, e);
            check_bounds(e, buf, step);
            if (::testing::Test::HasFatalFailure()) return;
        }
    }
}

}  // namespace

TEST(HizZMask, ClearedEntryBoundsClearValue) {
    ZMaskEntry e = ZMaskEntry::cleared(32, 2, 1000);
    EXPECT_EQ(e.layer_mask(0), e.valid());
    EXPECT_TRUE(e.layer_mask(1).none());
    for (int s = 0; s < 32; ++s) {
        EXPECT_EQ(e.lower_bound(s), 1000u);
        EXPECT_EQ(e.upper_bound(s), 1000u);
    }
}

TEST(HizZMask, BruteForceLessFamilyIsConservative) {
    std::mt19937 rng(11);
    Stats st;
    for (int seq = 0; seq < 300; ++seq) {
        SimOptions o;
        o.fam = Family::Less;
        o.n = (seq % 3 == 0) ? 128 : (seq % 3 == 1 ? 32 : 1 + int(rng() % 40));
        o.layers = 2 + seq % 3;
        o.feedback = seq % 2 == 0;
        run_sequence(rng, o, 60, st);
        if (HasFatalFailure()) return;
    }
}

TEST(HizZMask, BruteForceGreaterFamilyIsConservative) {
    std::mt19937 rng(12);
    Stats st;
    for (int seq = 0; seq < 300; ++seq) {
        SimOptions o;
        o.fam = Family::Greater;
        o.n = (seq % 3 == 0) ? 128 : (seq % 3 == 1 ? 32 : 1 + int(rng() % 40));
        o.layers = 2 + seq % 3;
        o.feedback = seq % 2 == 0;
        run_sequence(rng, o, 60, st);
        if (HasFatalFailure()) return;
    }
}

TEST(HizZMask, BruteForceDirectionSwitchesAreConservative) {
    std::mt19937 rng(13);
    Stats st;
    for (int seq = 0; seq < 300; ++seq) {
        SimOptions o;
        o.fam = Family::Mixed;
        o.n = seq % 2 ? 32 : 128;
        o.layers = 2 + seq % 3;
        o.feedback = seq % 3 == 0;
        run_sequence(rng, o, 60, st);
        if (HasFatalFailure()) return;
    }
}

TEST(HizZMask, BruteForceWithPackedPrecisionIsConservative) {
    std::mt19937 rng(14);
    Stats st;
    const DepthFormat formats[] = {DepthFormat::Unorm16, DepthFormat::Unorm24,
                                   DepthFormat::Unorm32};
    for (int seq = 0; seq < 150; ++seq) {
        SimOptions o;
        o.fam = seq % 3 == 0 ? Family::Less : (seq % 3 == 1 ? Family::Greater : Family::Mixed);
        o.n = seq % 2 ? 32 : 128;
        o.layers = 2;
        o.quantize = true;
        o.format = formats[seq % 3];
        o.key_range = seq % 3 == 0 ? 65536u : (seq % 3 == 1 ? (1u << 24) : 0xFFFFFFFFu);
        run_sequence(rng, o, 40, st);
        if (HasFatalFailure()) return;
    }
}

TEST(HizZMask, CullsAtLeastAsMuchAsForward) {
    for (Family fam : {Family::Less, Family::Greater}) {
        std::mt19937 rng(fam == Family::Less ? 21 : 22);
        Stats st;
        for (int seq = 0; seq < 200; ++seq) {
            SimOptions o;
            o.fam = fam;
            o.n = 32;
            o.layers = 2;
            o.compare_forward = true;
            run_sequence(rng, o, 60, st);
            if (HasFatalFailure()) return;
        }
        EXPECT_GE(st.zmask_culled_samples, st.forward_culled_samples);
        EXPECT_GE(st.zmask_culled_tiles, st.forward_culled_tiles);
        EXPECT_GT(st.zmask_culled_samples, st.forward_culled_samples);
    }
}

// Hand case (Paper IV Fig. 3): a near roof over half the tile, then a far
// full-cover triangle (the sky), then a triangle behind the roof.
TEST(HizZMask, LayeredOcclusionCullsWhereForwardCannot) {
    const uint32_t clear = 1000;
    ZMaskEntry e = ZMaskEntry::cleared(32, 2, clear);
    CoarseEntry fwd{clear, clear};
    const ZMaskSamples half = range_mask(0, 16), all = e.valid();
    const CompareFunc f = CompareFunc::Less;
    // A: near, half the tile.
    zmask_update(f, true, e, half, 100, 110);
    forward_update(f, true, fwd, 100, 110, false);
    // Listing 3: layer 1 was empty, so the triangle layer replaces it.
    EXPECT_EQ(e.layer[1], 110u);
    EXPECT_EQ(e.layer_mask(1), half);
    EXPECT_EQ(e.layer[0], clear);
    EXPECT_EQ(fwd.zmax_key, clear);  // FORWARD cannot lower zmax on a partial cover
    // B: far, full cover; passes only where the clear value is.
    EXPECT_EQ(zmask_coarse_test(f, e, all, 500, 510).fail, half);  // B is behind A there
    zmask_update(f, true, e, all, 500, 510);
    forward_update(f, true, fwd, 500, 510, true);
    // The far half leaves layer 0 (510 < 1000), which empties and is replaced.
    EXPECT_EQ(e.single, 100u);
    EXPECT_EQ(e.layer_mask(1), half);
    EXPECT_EQ(e.layer[1], 110u);
    EXPECT_EQ(e.layer[0], 510u);
    EXPECT_EQ(fwd.zmax_key, 510u);
    // C: behind the roof, covering the roof half only.
    ZMaskTestResult r = zmask_coarse_test(f, e, half, 300, 310);
    EXPECT_EQ(r.decision, CoarseDecision::Cull);
    EXPECT_EQ(r.fail.count(), 16u);
    EXPECT_EQ(coarse_test(f, fwd, 300, 310), CoarseDecision::Ambiguous);
    // Listing 2 (no mask) sees [100, 510] like FORWARD and cannot cull either.
    EXPECT_EQ(zmask_coarse_test_nomask(f, e, 300, 310), CoarseDecision::Ambiguous);
    // C over the whole tile: half proven to fail, the far half ambiguous.
    r = zmask_coarse_test(f, e, all, 300, 310);
    EXPECT_EQ(r.fail, half);
    EXPECT_EQ(r.ambiguous, all & ~half);
    // In front of everything: pass.
    EXPECT_EQ(zmask_coarse_test(f, e, all, 10, 20).decision, CoarseDecision::Pass);
}

// Listing 4 with hand-computed distances. Layers: 0 = samples 0..15, 1 = 16..31;
// the triangle layer takes samples {0, 1, 16, 17}.
namespace {
ZMaskEntry two_layers(uint32_t z0, uint32_t z1) {
    ZMaskEntry e = ZMaskEntry::cleared(32, 2, 0);
    e.single = 0;
    e.layer[0] = z0;
    e.layer[1] = z1;
    e.assign(range_mask(16, 32), 1);
    return e;
}
ZMaskSamples tri_samples() {
    ZMaskSamples m;
    for (int s : {0, 1, 16, 17}) m.set(s);
    return m;
}
}  // namespace

TEST(HizZMask, MergeProseRuleDiffersFromPrintedListing) {
    // z0 = 10, z1 = 20, tri = 9: d_T0 = 1, d_T1 = 11, d_01 = 10. d_T0 is the
    // smallest, so the prose merges the triangle into layer 0. The printed first
    // test (d0 < d1 && d1 < d2) is false and would fall through to "merge layers
    // 0 and 1" (zmax0 = 20, zmax1 = 9).
    const uint32_t d0 = 1, d1 = 11, d2 = 10;
    EXPECT_FALSE(d0 < d1 && d1 < d2);  // printed
    EXPECT_TRUE(d0 < d1 && d0 < d2);   // prose
    ZMaskEntry e = two_layers(10, 20);
    MergeResult m = merge_closest_less(e, 9, tri_samples());
    EXPECT_EQ(m.choice, MergeChoice::TriWithLayer);
    EXPECT_EQ(m.a, 0);
    EXPECT_EQ(e.layer[0], 10u);  // max(10, 9)
    EXPECT_EQ(e.layer[1], 20u);
    EXPECT_EQ(e.layer_mask(0), range_mask(0, 16) | tri_samples());
    EXPECT_EQ(e.layer_mask(1), range_mask(18, 32));

    // Same through Listing 3: a Less triangle with zmax 9 over those samples.
    ZMaskEntry u = two_layers(10, 20);
    zmask_update(CompareFunc::Less, true, u, tri_samples(), 5, 9);
    EXPECT_EQ(u.layer[0], 10u);
    EXPECT_EQ(u.layer[1], 20u);
    EXPECT_EQ(u.layer_mask(0), range_mask(0, 16) | tri_samples());
    EXPECT_EQ(u.single, 0u);
}

TEST(HizZMask, MergeTriangleWithLayer1) {
    // z0 = 10, z1 = 20, tri = 19: d_T0 = 9, d_T1 = 1, d_01 = 10.
    ZMaskEntry e = two_layers(10, 20);
    MergeResult m = merge_closest_less(e, 19, tri_samples());
    EXPECT_EQ(m.choice, MergeChoice::TriWithLayer);
    EXPECT_EQ(m.a, 1);
    EXPECT_EQ(e.layer[0], 10u);
    EXPECT_EQ(e.layer[1], 20u);  // max(20, 19)
    EXPECT_EQ(e.layer_mask(1), range_mask(16, 32) | tri_samples());
    EXPECT_EQ(e.layer_mask(0), range_mask(2, 16));
}

TEST(HizZMask, MergeLayer0WithLayer1) {
    // z0 = 10, z1 = 12, tri = 50: d_T0 = 40, d_T1 = 38, d_01 = 2.
    ZMaskEntry e = two_layers(10, 12);
    MergeResult m = merge_closest_less(e, 50, tri_samples());
    EXPECT_EQ(m.choice, MergeChoice::LayerWithLayer);
    EXPECT_EQ(e.layer[0], 12u);  // max(10, 12)
    EXPECT_EQ(e.layer[1], 50u);  // the triangle layer
    EXPECT_EQ(e.layer_mask(1), tri_samples());
    EXPECT_EQ(e.layer_mask(0), e.valid() & ~tri_samples());
}

TEST(HizZMask, MergeTiesFollowTheListingOrder) {
    // d_T0 = d_T1 = 10 < d_01 = 20: not strictly smallest, Listing falls to T1.
    ZMaskEntry e = two_layers(10, 30);
    EXPECT_EQ(merge_closest_less(e, 20, tri_samples()).a, 1);
    EXPECT_EQ(e.layer[1], 30u);
    // d_T0 = d_01 = 10 < d_T1 = 20: Listing merges 0 and 1.
    e = two_layers(10, 20);
    EXPECT_EQ(merge_closest_less(e, 0, tri_samples()).choice, MergeChoice::LayerWithLayer);
    EXPECT_EQ(e.layer[0], 20u);
    EXPECT_EQ(e.layer[1], 0u);
}

TEST(HizZMask, MergeThreeLayersPicksClosestPair) {
    ZMaskEntry e = ZMaskEntry::cleared(32, 3, 0);
    e.layer[0] = 100;
    e.layer[1] = 200;
    e.layer[2] = 205;
    e.assign(range_mask(10, 20), 1);
    e.assign(range_mask(20, 32), 2);
    ZMaskSamples t;
    t.set(0);
    t.set(10);
    t.set(20);
    // Distances: T-layers 50, 50, 55; layers 100, 105, 5 -> merge layers 1 and 2.
    MergeResult m = merge_closest_less(e, 150, t);
    EXPECT_EQ(m.choice, MergeChoice::LayerWithLayer);
    EXPECT_EQ(m.a, 1);
    EXPECT_EQ(m.b, 2);
    EXPECT_EQ(e.layer[1], 205u);
    EXPECT_EQ(e.layer[2], 150u);
    EXPECT_EQ(e.layer_mask(2), t);
    EXPECT_EQ(e.layer_mask(1), range_mask(11, 20) | range_mask(21, 32));
    EXPECT_EQ(e.layer_mask(0), range_mask(1, 10));
}

TEST(HizZMask, GreaterRepresentationMirrorsLess) {
    // Greater family on a tile cleared to 0 (near = large keys).
    ZMaskEntry e = ZMaskEntry::cleared(32, 2, 0, ZDirection::Greater);
    const ZMaskSamples half = range_mask(0, 16), all = e.valid();
    zmask_update(CompareFunc::Greater, true, e, half, 890, 900);
    EXPECT_EQ(e.single, 900u);     // zmax
    EXPECT_EQ(e.layer[1], 890u);   // zmin of layer 1 (the near half)
    EXPECT_EQ(e.layer_mask(1), half);
    zmask_update(CompareFunc::Greater, true, e, all, 490, 500);
    EXPECT_EQ(e.layer[0], 490u);
    EXPECT_EQ(e.layer_mask(0), all & ~half);
    EXPECT_EQ(zmask_coarse_test(CompareFunc::Greater, e, half, 690, 700).decision,
              CoarseDecision::Cull);
    // Switch to Less: zmin = min of the zmin layers, zmax = zmax, mask cleared.
    convert_direction(e, ZDirection::Less);
    EXPECT_EQ(e.dir, ZDirection::Less);
    EXPECT_EQ(e.single, 490u);
    EXPECT_EQ(e.layer[0], 900u);
    EXPECT_EQ(e.layer_mask(0), all);
}

TEST(HizZMask, FeedbackTightensToExactLayerBounds) {
    ZMaskEntry e = ZMaskEntry::cleared(32, 2, 1000);
    const ZMaskSamples half = range_mask(0, 16);
    zmask_update(CompareFunc::Less, true, e, half, 100, 200);
    std::vector<uint32_t> buf(32, 1000);
    for (int s = 0; s < 16; ++s) buf[s] = 120 + uint32_t(s);
    ZMaskFeedback fb = zmask_exact_feedback(e, buf.data());
    EXPECT_TRUE(zmask_apply_feedback(e, fb));
    EXPECT_EQ(e.single, 120u);
    EXPECT_EQ(e.layer[1], 135u);
    EXPECT_EQ(e.layer[0], 1000u);
    ZMaskEntry g = ZMaskEntry::cleared(32, 2, 0, ZDirection::Greater);
    EXPECT_FALSE(zmask_apply_feedback(g, fb));  // other direction: ignored
}

// ---- PACKED ZMASK number format ----

TEST(HizZMaskPacked, CodesAreMonotoneAndRoundTripExactly) {
    EXPECT_EQ(packed_value(0), 0.0);
    EXPECT_EQ(packed_value(kPackedOne), 1.0);
    EXPECT_EQ(packed_value(0x7000), 0.5);
    EXPECT_EQ(packed_value(1), 1.0 / 33554432.0);
    for (uint32_t c = 0; c <= kPackedOne; ++c) {
        if (c) { ASSERT_LT(packed_value(uint16_t(c - 1)), packed_value(uint16_t(c))); }
        ASSERT_EQ(pack_depth_down(packed_value(uint16_t(c))), c);
        ASSERT_EQ(pack_depth_up(packed_value(uint16_t(c))), c);
    }
}

TEST(HizZMaskPacked, DoubleRoundingBoundsTheInput) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 200000; ++i) {
        double d = u(rng);
        if (i % 2) d = std::ldexp(d, -int(rng() % 30));  // dense near 0 as well
        uint16_t lo = pack_depth_down(d), hi = pack_depth_up(d);
        ASSERT_LE(packed_value(lo), d);
        ASSERT_GE(packed_value(hi), d);
        ASSERT_LE(hi - lo, 1);  // tight: adjacent codes
        if (lo < kPackedOne) { ASSERT_GT(packed_value(uint16_t(lo + 1)), d); }
        if (hi > 0) { ASSERT_LT(packed_value(uint16_t(hi - 1)), d); }
    }
    EXPECT_EQ(pack_depth_up(1.0), kPackedOne);
    EXPECT_EQ(pack_depth_down(0.0), 0);
    EXPECT_EQ(pack_depth_up(2.0), kPackedOne);
    EXPECT_EQ(pack_depth_down(-1.0), 0);
}

namespace {
// Exact comparison value(code) vs depth of key for unorm formats (test's own).
int cmp_unorm(uint16_t code, uint64_t key, int bits) {
    const uint64_t maxk = (uint64_t(1) << bits) - 1;
    unsigned __int128 l = (unsigned __int128)packed_numerator(code) * maxk;
    unsigned __int128 r = (unsigned __int128)key << 25;
    return l < r ? -1 : (l > r ? 1 : 0);
}
// Sign of value(code) - depth(key) for the float formats, exactly. For the
// complementary format depth = 1 - c is not exact in double for tiny c, so
// compare c with 1 - value (exact) instead.
int cmp_float(DepthFormat f, uint16_t code, uint32_t key) {
    float c;
    uint32_t w = key_to_stored(f, key);
    std::memcpy(&c, &w, 4);
    double v = packed_value(code);
    if (f == DepthFormat::Float32) return v < c ? -1 : (v > c ? 1 : 0);
    double one_minus_v = 1.0 - v;  // exact: v = V / 2^25
    return c < one_minus_v ? -1 : (c > one_minus_v ? 1 : 0);
}
void check_key(DepthFormat f, uint32_t key, int bits) {
    uint16_t lo = pack_key_down(f, key), hi = pack_key_up(f, key);
    if (bits) {
        ASSERT_LE(cmp_unorm(lo, key, bits), 0) << key;
        ASSERT_GE(cmp_unorm(hi, key, bits), 0) << key;
        if (lo < kPackedOne) { ASSERT_GT(cmp_unorm(uint16_t(lo + 1), key, bits), 0) << key; }
        if (hi > 0) { ASSERT_LT(cmp_unorm(uint16_t(hi - 1), key, bits), 0) << key; }
    } else {
        ASSERT_LE(cmp_float(f, lo, key), 0) << key;
        ASSERT_GE(cmp_float(f, hi, key), 0) << key;
        if (lo < kPackedOne) { ASSERT_GT(cmp_float(f, uint16_t(lo + 1), key), 0) << key; }
        if (hi > 0) { ASSERT_LT(cmp_float(f, uint16_t(hi - 1), key), 0) << key; }
    }
    // Round trips bound the input key.
    ASSERT_LE(unpack_key_down(f, lo), key) << key;
    ASSERT_GE(unpack_key_up(f, hi), key) << key;
}
}  // namespace

TEST(HizZMaskPacked, Unorm16ExhaustiveKeys) {
    for (uint32_t k = 0; k < 65536; ++k) {
        check_key(DepthFormat::Unorm16, k, 16);
        if (HasFatalFailure()) return;
    }
}

TEST(HizZMaskPacked, Unorm24And32DenseKeys) {
    std::mt19937 rng(7);
    for (int i = 0; i < 100000; ++i) {
        uint32_t k24 = (i < 4096) ? uint32_t(i) : rng() & 0xFFFFFFu;
        check_key(DepthFormat::Unorm24, k24, 24);
        uint32_t k32 = (i < 4096) ? 0xFFFFFFFFu - uint32_t(i) : rng();
        check_key(DepthFormat::Unorm32, k32, 32);
        if (HasFatalFailure()) return;
    }
    check_key(DepthFormat::Unorm24, 0xFFFFFF, 24);
    check_key(DepthFormat::Unorm32, 0, 32);
}

TEST(HizZMaskPacked, FloatFormatsDenseKeys) {
    // Every 4099th float bit pattern in [0, 1] plus the neighbourhood of each code.
    for (DepthFormat f : {DepthFormat::Float32, DepthFormat::Float32Complementary}) {
        for (uint32_t w = 0; w <= 0x3F800000u; w += 4099) {
            check_key(f, depth_key(f, w), 0);
            if (HasFatalFailure()) return;
        }
        for (uint32_t c = 0; c <= kPackedOne; c += 7) {
            double v = packed_value(uint16_t(c));
            float x = float(f == DepthFormat::Float32 ? v : 1.0 - v);
            uint32_t w;
            std::memcpy(&w, &x, 4);
            for (uint32_t dw = 0; dw < 3; ++dw) {
                if (w >= 1 + dw) check_key(f, depth_key(f, w - 1 - dw), 0);
                if (w + dw <= 0x3F800000u) check_key(f, depth_key(f, w + dw), 0);
            }
            if (HasFatalFailure()) return;
        }
        check_key(f, depth_key(f, clear_word(f)), 0);
    }
}

TEST(HizZMaskPacked, UnpackIsTightForUnorm16) {
    // unpack_key_down is the largest key at or below the value, up the smallest at or above.
    for (uint32_t c = 0; c <= kPackedOne; ++c) {
        uint32_t kd = unpack_key_down(DepthFormat::Unorm16, uint16_t(c));
        uint32_t ku = unpack_key_up(DepthFormat::Unorm16, uint16_t(c));
        ASSERT_LE(cmp_unorm(uint16_t(c), kd, 16), 1);
        ASSERT_GE(cmp_unorm(uint16_t(c), kd, 16), 0);
        if (kd < 65535) { ASSERT_LT(cmp_unorm(uint16_t(c), kd + 1, 16), 0); }
        ASSERT_LE(cmp_unorm(uint16_t(c), ku, 16), 0);
        if (ku > 0) { ASSERT_GT(cmp_unorm(uint16_t(c), ku - 1, 16), 0); }
    }
}
