// TZSLICE (Paper IV §5): a bound per 4x4x1 slice (pixels x one time stratum),
// checked against a brute-force per-sample buffer of one depth tile: every
// cull is right, the slice bounds hold every stored sample after forward
// updates, exact feedback and direction switches; the direction bit survives
// storage conservatively; a worked example where the time slices cull what a
// whole-tile zmax cannot.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "rtl_models/depth_format.h"
#include "rtl_models/hiz_tzslice.h"

using namespace stochz;

namespace {

TzSliceCoverage coverage_of(const TzSliceLayout& l, const std::vector<bool>& cov) {
    TzSliceCoverage c;
    c.covered.assign(size_t(l.slices()), 0);
    for (size_t i = 0; i < cov.size(); ++i)
        if (cov[i]) ++c.covered[size_t(l.slice_of(int(i)))];
    return c;
}

void check_bounds(const TzSliceLayout& l, const TzSliceEntry& e, const std::vector<uint32_t>& buf, int step) {
    for (size_t i = 0; i < buf.size(); ++i) {
        uint32_t b = e.bound[size_t(l.slice_of(int(i)))];
        if (e.dir == ZDirection::Less) ASSERT_LE(buf[i], b) << "step " << step << " sample " << i;
        else ASSERT_GE(buf[i], b) << "step " << step << " sample " << i;
    }
}

}  // namespace

TEST(HizTzSlice, SliceLayoutIsFourByFourByOneTimeStratum) {
    TzSliceLayout l{8, 8, 4};
    EXPECT_EQ(l.slices(), 16);
    EXPECT_EQ(l.bytes(), 64u);  // 2 bits a sample, as in the paper
    std::vector<int> count(16, 0);
    for (int i = 0; i < 256; ++i) {
        int pix = i / 4, j = i % 4, lx = pix % 8, ly = pix / 8;
        int s = l.slice_of(i);
        ++count[size_t(s)];
        EXPECT_EQ(s % 4, j) << "a slice holds one time stratum";
        EXPECT_EQ(s / 4, (ly / 4) * 2 + lx / 4);
    }
    for (int c : count) EXPECT_EQ(c, 16);
}

TEST(HizTzSlice, DirectionBitStoredConservatively) {
    TzSliceLayout l{4, 4, 1};
    for (ZDirection d : {ZDirection::Less, ZDirection::Greater})
        for (uint32_t v : {0u, 1u, 2u, 1000u, 0xfffffeu, 0xffffffffu}) {
            TzSliceEntry e;
            e.dir = d;
            e.bound = {v};
            uint8_t buf[4];
            tzslice_store(e, buf);
            TzSliceEntry r = tzslice_load(l, buf);
            EXPECT_EQ(r.dir, d) << v;
            if (d == ZDirection::Less) { EXPECT_GE(r.bound[0], v); EXPECT_LE(r.bound[0] - v, 1u); }
            else { EXPECT_LE(r.bound[0], v); EXPECT_LE(v - r.bound[0], 1u); }
        }
}

// An occluder written only at time stratum 0 (a moving object's early position);
// a later triangle behind it, also only at stratum 0: the stratum-0 slices cull
// it, a single zmax over the whole tile (1000 from the other strata) cannot.
TEST(HizTzSlice, TimeSlicesCullWhatAWholeTileZmaxCannot) {
    TzSliceLayout l{8, 8, 4};
    std::vector<uint32_t> buf(256, 1000);
    for (int i = 0; i < 256; i += 4) buf[size_t(i)] = 100;  // stratum 0: occluder at 100
    TzSliceEntry e = TzSliceEntry::cleared(l, 1000);
    tzslice_feedback(l, e, buf.data());
    std::vector<bool> cov(256, false);
    for (int i = 0; i < 256; i += 4) cov[size_t(i)] = true;
    TzSliceCoverage c = coverage_of(l, cov);
    EXPECT_EQ(tzslice_test(CompareFunc::Less, e, c, 500, 600), CoarseDecision::Cull);
    CoarseEntry whole = tzslice_interval(e);
    EXPECT_EQ(whole.zmax_key, 1000u);
    EXPECT_EQ(coarse_test(CompareFunc::Less, CoarseEntry{100, whole.zmax_key}, 500, 600), CoarseDecision::Ambiguous);
    // The same triangle at stratum 1 is in front of nothing: not culled.
    std::vector<bool> cov1(256, false);
    for (int i = 1; i < 256; i += 4) cov1[size_t(i)] = true;
    EXPECT_EQ(tzslice_test(CompareFunc::Less, e, coverage_of(l, cov1), 500, 600), CoarseDecision::Ambiguous);
}

TEST(HizTzSlice, BruteForceSequencesAreConservative) {
    std::mt19937 rng(21);
    long culled = 0, culled_samples_checked = 0, switches = 0;
    for (int seq = 0; seq < 300; ++seq) {
        TzSliceLayout l = seq % 3 == 0 ? TzSliceLayout{4, 4, 1} : seq % 3 == 1 ? TzSliceLayout{8, 8, 4} : TzSliceLayout{8, 4, 2};
        const int n = l.tile_w * l.tile_h * l.n;
        const bool mixed = seq % 4 == 3, greater = !mixed && (seq & 1);
        const uint32_t clear = greater ? 0 : 4095;
        TzSliceEntry e = TzSliceEntry::cleared(l, clear);
        e.dir = greater ? ZDirection::Greater : ZDirection::Less;
        std::vector<uint32_t> buf(static_cast<size_t>(n), clear), z(static_cast<size_t>(n));
        std::vector<bool> cov(static_cast<size_t>(n));
        for (int step = 0; step < 80; ++step) {
            CompareFunc f;
            uint32_t r = rng() % 20;
            if (r == 0) f = CompareFunc::Always;
            else if (r == 1) f = CompareFunc::NotEqual;
            else if (r == 2) f = CompareFunc::Equal;
            else if (mixed ? (rng() & 1) : greater) f = (rng() & 1) ? CompareFunc::Greater : CompareFunc::GreaterEqual;
            else f = (rng() & 1) ? CompareFunc::Less : CompareFunc::LessEqual;
            const bool write = rng() % 6 != 0;
            // Coverage: whole tile, some time strata only (motion), or random.
            const int kind = int(rng() % 3);
            const uint32_t strata = rng();
            for (int i = 0; i < n; ++i)
                cov[size_t(i)] = kind == 0 ? true : kind == 1 ? ((strata >> (i % l.n)) & 1u) : rng() % 2 == 0;
            uint32_t lo = rng() % 4096, hi = std::min<uint32_t>(4095u, lo + uint32_t(rng() % 600));
            uint32_t zlo = UINT32_MAX, zhi = 0;
            for (int i = 0; i < n; ++i) {
                z[size_t(i)] = lo + rng() % (hi - lo + 1);
                if (cov[size_t(i)]) { zlo = std::min(zlo, z[size_t(i)]); zhi = std::max(zhi, z[size_t(i)]); }
            }
            if (zlo == UINT32_MAX) continue;
            TzSliceCoverage c = coverage_of(l, cov);
            CoarseDecision d = tzslice_test(f, e, c, zlo, zhi);
            for (int i = 0; i < n; ++i) {
                if (!cov[size_t(i)]) continue;
                bool pass = depth_compare(f, z[size_t(i)], buf[size_t(i)]);
                if (d == CoarseDecision::Cull) { ASSERT_FALSE(pass) << "seq " << seq << " step " << step; ++culled_samples_checked; }
                if (d == CoarseDecision::Pass) { ASSERT_TRUE(pass); }
            }
            culled += d == CoarseDecision::Cull;
            for (int i = 0; i < n; ++i)
                if (cov[size_t(i)] && write && depth_compare(f, z[size_t(i)], buf[size_t(i)])) buf[size_t(i)] = z[size_t(i)];
            if (d != CoarseDecision::Cull) {
                ZDirection before = e.dir;
                tzslice_forward_update(f, write, e, c, zlo, zhi);
                switches += e.dir != before;
            }
            check_bounds(l, e, buf, step);
            if (HasFatalFailure()) return;
            if (rng() % 2) {  // instant feedback (not after every tile)
                tzslice_feedback(l, e, buf.data());
                check_bounds(l, e, buf, step);
                if (HasFatalFailure()) return;
            }
            // Through memory and back.
            std::vector<uint8_t> mem(l.bytes());
            tzslice_store(e, mem.data());
            e = tzslice_load(l, mem.data());
            check_bounds(l, e, buf, step);
            if (HasFatalFailure()) return;
        }
    }
    EXPECT_GT(culled, 0);
    EXPECT_GT(culled_samples_checked, 0);
    EXPECT_GT(switches, 0);
}
