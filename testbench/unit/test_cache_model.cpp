// Cache model against a plain reference: per set, a list in LRU order.
#include <gtest/gtest.h>

#include <set>

#include <list>
#include <map>
#include <random>

#include "rtl_models/cache_model.h"

using namespace stochz;

TEST(CacheModel, MatchesAnLruListReference) {
    for (uint32_t ways : {1u, 2u, 4u, 0u}) {
        CacheModel c(4096, 64, ways);
        const uint32_t W = c.ways(), S = c.sets();
        std::map<uint32_t, std::list<uint64_t>> ref;  // set -> lines, most recent first
        std::map<uint64_t, uint8_t> value;            // data written to a cached line
        std::mt19937 rng(ways);
        uint64_t hits = 0, refhits = 0;
        for (int i = 0; i < 50000; ++i) {
            uint64_t addr = uint64_t(rng() % 300) * 64 + rng() % 64;
            uint64_t line = addr / 64 * 64;
            uint32_t set = uint32_t((addr / 64) % S);
            auto& l = ref[set];
            auto it = std::find(l.begin(), l.end(), line);
            bool rhit = it != l.end();
            if (rhit) { l.erase(it); ++refhits; }
            else if (l.size() == W) l.pop_back();
            l.push_front(line);

            CacheModel::Slot s;
            bool hit = c.lookup(addr, s);
            ASSERT_EQ(hit, rhit) << "access " << i;
            if (hit) {
                ++hits;
                ASSERT_EQ(c.data(s)[0], value[line]);
            } else {
                CacheModel::Victim v;
                s = c.victim_slot(addr, v);
                if (v.valid) {
                    ASSERT_EQ(std::find(l.begin(), l.end(), v.addr), l.end()) << "evicted a line the reference keeps";
                }
                c.fill(s, addr, false);
            }
            uint8_t x = uint8_t(rng());
            c.data(s)[0] = x;
            value[line] = x;
        }
        EXPECT_EQ(hits, refhits);
        EXPECT_GT(hits, 1000u);
    }
}

TEST(CacheModel, FlushVisitsEachDirtyLineOnce) {
    CacheModel c(1024, 64, 2);
    CacheModel::Slot s;
    CacheModel::Victim v;
    for (uint64_t a : {0ull, 64ull, 128ull}) {
        s = c.victim_slot(a, v);
        c.fill(s, a, a != 64);
    }
    int n = 0;
    c.for_each_dirty([&](uint64_t addr, uint8_t*) { EXPECT_NE(addr, 64u); ++n; });
    EXPECT_EQ(n, 2);
    c.for_each_dirty([&](uint64_t, uint8_t*) { ++n; });
    EXPECT_EQ(n, 2);
}

TEST(CacheModel, XorIndexSpreadsAFixedStrideOverEverySet) {
    // 32 lines of 64 B, 4 ways: 8 sets. Lines at a stride of 4 (the first
    // line of each 4-line tile, as compressed tiles in a pre-cache cache)
    // reach 2 sets by modulo and all 8 XOR-folded.
    for (bool x : {false, true}) {
        CacheModel c(2048, 64, 4, x);
        std::set<uint32_t> sets;
        for (uint64_t t = 0; t < 64; ++t) {
            CacheModel::Victim v;
            sets.insert(c.victim_slot(t * 256, v).set);
        }
        EXPECT_EQ(sets.size(), x ? 8u : 2u) << (x ? "xor" : "modulo");
        // Either way a line is found where it was filled, and nowhere else.
        CacheModel::Victim v;
        CacheModel::Slot s = c.victim_slot(4096 + 64, v), f;
        c.fill(s, 4096 + 64, false);
        EXPECT_TRUE(c.find(4096 + 64, f));
        EXPECT_EQ(f.set, s.set);
        EXPECT_FALSE(c.find(4096, f));
    }
}
