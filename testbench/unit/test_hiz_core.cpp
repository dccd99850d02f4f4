// HiZ coarse test and forward update against a brute-force per-sample truth:
// a Cull decision must mean no covered sample passes, Pass that all do; the
// updated entry must still bound every stored sample.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "rtl_models/depth_format.h"
#include "rtl_models/hiz_core.h"

using namespace stochz;

TEST(HizCore, CoarseDecisionsAreConservativeForEveryCompareFunction) {
    std::mt19937 rng(1);
    const int n = 32;
    for (int f = 0; f < 8; ++f) {
        CompareFunc cf = CompareFunc(f);
        int culls = 0, passes = 0;
        for (int iter = 0; iter < 20000; ++iter) {
            uint32_t range = 1 + rng() % 64;
            std::vector<uint32_t> stored(n), tri(n);
            std::vector<bool> covered(n);
            uint32_t base = rng() % 64, tbase = rng() % 128, trange = 1 + rng() % 16;
            for (int i = 0; i < n; ++i) {
                stored[i] = base + rng() % range;
                tri[i] = tbase + rng() % trange;
                covered[i] = rng() % 3 != 0;
            }
            CoarseEntry e{*std::min_element(stored.begin(), stored.end()),
                          *std::max_element(stored.begin(), stored.end())};
            // Triangle bounds over its covered samples (as the rasterizer computes them).
            uint32_t lo = UINT32_MAX, hi = 0;
            bool any = false, full = true;
            for (int i = 0; i < n; ++i) {
                if (!covered[i]) { full = false; continue; }
                any = true;
                lo = std::min(lo, tri[i]);
                hi = std::max(hi, tri[i]);
            }
            if (!any) continue;
            CoarseDecision d = coarse_test(cf, e, lo, hi);
            for (int i = 0; i < n; ++i) {
                if (!covered[i]) continue;
                bool pass = depth_compare(cf, tri[i], stored[i]);
                if (d == CoarseDecision::Cull) {
                    ASSERT_FALSE(pass) << compare_name(cf);
                }
                if (d == CoarseDecision::Pass) {
                    ASSERT_TRUE(pass) << compare_name(cf);
                }
            }
            culls += d == CoarseDecision::Cull;
            passes += d == CoarseDecision::Pass;
            if (d == CoarseDecision::Cull) continue;
            // Apply the depth test exactly, then check the forward update bounds the result.
            for (int i = 0; i < n; ++i)
                if (covered[i] && depth_compare(cf, tri[i], stored[i])) stored[i] = tri[i];
            forward_update(cf, true, e, lo, hi, full);
            for (int i = 0; i < n; ++i) {
                ASSERT_LE(e.zmin_key, stored[i]) << compare_name(cf);
                ASSERT_GE(e.zmax_key, stored[i]) << compare_name(cf);
            }
        }
        // Not vacuous: the interesting decisions happen (except where the function cannot cull/pass).
        if (cf == CompareFunc::Less || cf == CompareFunc::Greater) {
            EXPECT_GT(culls, 100) << compare_name(cf);
            EXPECT_GT(passes, 100) << compare_name(cf);
        }
    }
}

TEST(HizCore, ForwardUpdateMovesZmaxOnlyOnFullCoverage) {
    CoarseEntry e{100, 200};
    forward_update(CompareFunc::Less, true, e, 50, 80, false);
    EXPECT_EQ(e.zmin_key, 50u);
    EXPECT_EQ(e.zmax_key, 200u);
    forward_update(CompareFunc::Less, true, e, 50, 80, true);
    EXPECT_EQ(e.zmax_key, 80u);
    CoarseEntry g{100, 200};
    forward_update(CompareFunc::Less, false, g, 10, 20, true);  // no depth write: no change
    EXPECT_EQ(g.zmin_key, 100u);
    EXPECT_EQ(g.zmax_key, 200u);
}
