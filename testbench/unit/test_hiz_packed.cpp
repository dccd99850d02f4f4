// PACKED ZMASK (Paper IV §4.1, §5): the 128-bit memory form of a 128-sample
// two-layer ZMASK tile. Checked against plain per-sample references:
// - the block-compressed mask round-trips exactly when it fits (cost formula
//   c = 2 s/b + (b-1) m of the paper), and when it does not, only whole blocks
//   move, only to the farther layer, and just enough of them;
// - decoded bounds contain the original ones (4e11m rounding: near down, far up);
// - over random triangle sequences with the tile packed ("evicted") at random
//   steps, every coarse verdict agrees with the exact per-sample depth test and
//   the bounds hold every stored sample, in both compare directions;
// - one step from the same state, the packed tile culls a subset of what the
//   plain ZMASK tile culls (it is a loosening of it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "rtl_models/depth_format.h"
#include "rtl_models/hiz_packed.h"

using namespace stochz;

namespace {

// A mask with exactly `mixed` mixed 8-sample blocks (others uniform, random layer).
ZMaskSamples mask_with_mixed(std::mt19937& rng, int mixed) {
    std::vector<int> blocks(kPackedBlocks);
    for (int k = 0; k < kPackedBlocks; ++k) blocks[size_t(k)] = k;
    std::shuffle(blocks.begin(), blocks.end(), rng);
    ZMaskSamples m;
    for (int j = 0; j < kPackedBlocks; ++j) {
        int k = blocks[size_t(j)];
        uint32_t b;
        if (j < mixed) { do b = rng() & 0xffu; while (b == 0 || b == 0xffu); }
        else b = (rng() & 1) ? 0xffu : 0u;
        for (int i = 0; i < 8; ++i) m[size_t(k * 8 + i)] = (b >> i) & 1u;
    }
    return m;
}

ZMaskEntry random_entry(std::mt19937& rng, DepthFormat f, ZDirection dir, int mixed) {
    ZMaskEntry e = ZMaskEntry::cleared(kPackedSamples, 2, 0, dir);
    // Keys of random depths in [0, 1], some tiny (where 4e11m is finer than the format).
    auto key = [&] {
        double d = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
        if (rng() % 4 == 0) d = std::ldexp(d, -int(rng() % 24));
        return depth_key(f, encode_depth(f, float(d)));
    };
    uint32_t a = key(), b = key(), c = key();
    // single is the near bound of both layers.
    if (dir == ZDirection::Less) { e.single = std::min({a, b, c}); e.layer[0] = b; e.layer[1] = c; }
    else { e.single = std::max({a, b, c}); e.layer[0] = b; e.layer[1] = c; }
    e.sel0 = mask_with_mixed(rng, mixed);
    return e;
}

// Per-sample bounds of `loose` contain those of `tight`.
void expect_contains(const ZMaskEntry& loose, const ZMaskEntry& tight) {
    for (int s = 0; s < kPackedSamples; ++s) {
        ASSERT_LE(loose.lower_bound(s), tight.lower_bound(s)) << "sample " << s;
        ASSERT_GE(loose.upper_bound(s), tight.upper_bound(s)) << "sample " << s;
    }
}

}  // namespace

TEST(HizPacked, LayoutSizesMatchPaper) {
    EXPECT_EQ(3 * 15 + 1 + kPackedMaskBits, 128);           // 45 b values + dir + 82 b mask
    EXPECT_EQ(kPackedTilesPerLine * kPackedTileBytes, 64);  // memory line
    EXPECT_EQ(kPackedTilesPerLine * kPackedCacheTileBytes, 112);  // cache line
    EXPECT_EQ(kPackedCacheTileBytes * 8, 128 + 3 * 32);     // "128 + 3 * 32 = 224 b"
    EXPECT_EQ(kPackedMaxMixedBlocks, 7);
}

TEST(HizPacked, MaskCostFollowsPaperFormula) {
    std::mt19937 rng(1);
    for (int m = 0; m <= kPackedBlocks; ++m) {
        ZMaskSamples s = mask_with_mixed(rng, m);
        EXPECT_EQ(packed_mixed_blocks(s), m);
        EXPECT_EQ(packed_mask_cost(s), 2 * 128 / 8 + (8 - 1) * m);
    }
}

TEST(HizPacked, RoundTripLosslessMaskWhenItFits) {
    std::mt19937 rng(2);
    for (DepthFormat f : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Float32,
                          DepthFormat::Float32Complementary}) {
        for (int it = 0; it < 4000; ++it) {
            ZDirection dir = (it & 1) ? ZDirection::Greater : ZDirection::Less;
            ZMaskEntry e = random_entry(rng, f, dir, int(rng() % (kPackedMaxMixedBlocks + 1)));
            uint8_t buf[kPackedTileBytes];
            ASSERT_EQ(packed_encode(f, e, buf), 0);
            ZMaskEntry d = packed_decode(f, buf);
            ASSERT_EQ(d.dir, e.dir);
            ASSERT_EQ(d.sel0, e.sel0) << "mask must be exact when it fits";
            expect_contains(d, e);
            if (HasFatalFailure()) return;
            // A decoded tile packs to itself: repeated evictions do not drift the bounds.
            uint8_t again[kPackedTileBytes];
            packed_encode(f, d, again);
            ZMaskEntry d2 = packed_decode(f, again);
            ASSERT_EQ(d2.single, d.single);
            ASSERT_EQ(d2.layer[0], d.layer[0]);
            ASSERT_EQ(d2.layer[1], d.layer[1]);
            ASSERT_EQ(d2.sel0, d.sel0);
        }
    }
}

TEST(HizPacked, ForcedBlocksMoveWholeToTheFartherLayer) {
    std::mt19937 rng(3);
    long forced_total = 0;
    for (int it = 0; it < 4000; ++it) {
        ZDirection dir = (it & 1) ? ZDirection::Greater : ZDirection::Less;
        const int mixed = kPackedMaxMixedBlocks + 1 + int(rng() % (kPackedBlocks - kPackedMaxMixedBlocks));
        ZMaskEntry e = random_entry(rng, DepthFormat::Unorm24, dir, mixed);
        uint8_t buf[kPackedTileBytes];
        const int forced = packed_encode(DepthFormat::Unorm24, e, buf);
        ASSERT_EQ(forced, mixed - kPackedMaxMixedBlocks) << "force just enough blocks";
        forced_total += forced;
        ZMaskEntry d = packed_decode(DepthFormat::Unorm24, buf);
        ASSERT_EQ(packed_mixed_blocks(d.sel0), kPackedMaxMixedBlocks);
        // The farther layer, by the plain bounds.
        const int far = dir == ZDirection::Less ? (e.layer[1] >= e.layer[0] ? 1 : 0) : (e.layer[1] <= e.layer[0] ? 1 : 0);
        int changed_blocks = 0;
        for (int k = 0; k < kPackedBlocks; ++k) {
            bool changed = false;
            for (int i = 0; i < 8; ++i) {
                int s = k * 8 + i;
                if (d.layer_of(s) != e.layer_of(s)) {
                    ASSERT_EQ(d.layer_of(s), far) << "sample " << s << " moved to the nearer layer";
                    changed = true;
                }
            }
            if (changed) {
                ++changed_blocks;
                for (int i = 0; i < 8; ++i) ASSERT_EQ(d.layer_of(k * 8 + i), far) << "block " << k << " not uniform";
            }
        }
        ASSERT_LE(changed_blocks, forced);
        expect_contains(d, e);  // never a non-conservative bit
        if (HasFatalFailure()) return;
    }
    EXPECT_GT(forced_total, 0);
}

namespace {

struct SeqTotals {
    long packed_cull = 0, zmask_cull = 0, forward_cull = 0, forced_writes = 0, steps = 0;
};

// Random triangle sequence on one 128-sample tile: ZMASK (plain), PACKED
// (plain between "evictions", packed/unpacked at random steps) and FORWARD,
// all against the exact per-sample buffer.
void run_packed_sequence(std::mt19937& rng, DepthFormat f, bool mixed_dirs, int steps, SeqTotals& t) {
    const int n = kPackedSamples;
    const uint32_t top = f == DepthFormat::Unorm16 ? 0xffffu : 0xffffffu;
    const bool greater0 = !mixed_dirs && (rng() & 1);
    const uint32_t clear = greater0 ? 0 : top;
    const ZDirection d0 = greater0 ? ZDirection::Greater : ZDirection::Less;
    ZMaskEntry z = ZMaskEntry::cleared(n, 2, clear, d0), p = z;
    CoarseEntry fwd{clear, clear};
    std::vector<uint32_t> buf(static_cast<size_t>(n), clear), zs(static_cast<size_t>(n));
    // Depths clustered in a band so triangles occlude each other.
    const uint32_t band_lo = rng() % (top / 2), band = top / 8 + 1;
    for (int step = 0; step < steps; ++step) {
        CompareFunc fn;
        uint32_t r = rng() % 16;
        if (r == 0) fn = CompareFunc::Always;
        else if (r == 1) fn = CompareFunc::Equal;
        else if (mixed_dirs ? (rng() & 1) : greater0) fn = (rng() & 1) ? CompareFunc::Greater : CompareFunc::GreaterEqual;
        else fn = (rng() & 1) ? CompareFunc::Less : CompareFunc::LessEqual;
        bool write = rng() % 8 != 0;
        ZMaskSamples cov;
        int kind = int(rng() % 4);
        int a = int(rng() % n), b = a + 1 + int(rng() % (n - a));
        for (int s = 0; s < n; ++s) cov[size_t(s)] = kind == 0 ? true : kind == 1 ? (s >= a && s < b) : (rng() % 3 != 0);
        uint32_t lo = band_lo + rng() % band, hi = std::min<uint32_t>(top, lo + uint32_t(rng() % (band / 4 + 1)));
        uint32_t zlo = UINT32_MAX, zhi = 0;
        for (int s = 0; s < n; ++s) {
            zs[size_t(s)] = lo + rng() % (hi - lo + 1);
            if (cov[size_t(s)]) { zlo = std::min(zlo, zs[size_t(s)]); zhi = std::max(zhi, zs[size_t(s)]); }
        }
        if (cov.none()) continue;
        lo = zlo;
        hi = zhi;
        ++t.steps;
        // One step from the same state: the packed form of p culls no more than p.
        uint8_t pk[kPackedTileBytes];
        packed_encode(f, p, pk);
        ZMaskEntry q = packed_decode(f, pk);
        ZMaskTestResult rp = zmask_coarse_test(fn, p, cov, lo, hi), rq = zmask_coarse_test(fn, q, cov, lo, hi);
        ASSERT_TRUE((rq.fail & ~rp.fail).none()) << "packed culls a sample the plain tile does not";
        ASSERT_TRUE((rq.pass & ~rp.pass).none());
        // Evicted at random: the packed form is what comes back.
        if (rng() % 3 == 0) { t.forced_writes += packed_force_mask(p) > 0; p = q; rp = rq; }
        ZMaskTestResult rz = zmask_coarse_test(fn, z, cov, lo, hi);
        CoarseDecision fd = coarse_test(fn, fwd, lo, hi);
        for (int s = 0; s < n; ++s) {
            if (!cov[size_t(s)]) continue;
            bool pass = depth_compare(fn, zs[size_t(s)], buf[size_t(s)]);
            ASSERT_FALSE(rp.fail[size_t(s)] && pass) << "step " << step << ": packed culled a passing sample";
            ASSERT_FALSE(rp.pass[size_t(s)] && !pass) << "step " << step << ": packed passed a failing sample";
            ASSERT_FALSE(rz.fail[size_t(s)] && pass);
            if (fd == CoarseDecision::Cull) { ASSERT_FALSE(pass); }
        }
        t.packed_cull += long(rp.fail.count());
        t.zmask_cull += long(rz.fail.count());
        if (fd == CoarseDecision::Cull) t.forward_cull += long(cov.count());
        for (int s = 0; s < n; ++s)
            if (cov[size_t(s)] && write && depth_compare(fn, zs[size_t(s)], buf[size_t(s)])) buf[size_t(s)] = zs[size_t(s)];
        if (rp.decision != CoarseDecision::Cull) zmask_update(fn, write, p, cov, lo, hi);
        if (rz.decision != CoarseDecision::Cull) zmask_update(fn, write, z, cov, lo, hi);
        if (fd != CoarseDecision::Cull) forward_update(fn, write, fwd, lo, hi, cov.count() == size_t(n));
        for (int s = 0; s < n; ++s) {
            ASSERT_LE(p.lower_bound(s), buf[size_t(s)]) << "step " << step;
            ASSERT_GE(p.upper_bound(s), buf[size_t(s)]) << "step " << step;
        }
    }
}

}  // namespace

TEST(HizPacked, BruteForceSequencesAreConservative) {
    std::mt19937 rng(4);
    SeqTotals t;
    for (int seq = 0; seq < 400; ++seq) {
        run_packed_sequence(rng, seq % 2 ? DepthFormat::Unorm16 : DepthFormat::Unorm24, seq % 4 == 3, 80, t);
        if (HasFatalFailure()) return;
    }
    // Not vacuous: culls happened and masks were forced.
    EXPECT_GT(t.packed_cull, 0);
    EXPECT_GT(t.forced_writes, 0);
    std::printf("[packed] steps=%ld culled samples: forward=%ld packed=%ld zmask=%ld forced_evictions=%ld\n", t.steps,
                t.forward_cull, t.packed_cull, t.zmask_cull, t.forced_writes);
}
