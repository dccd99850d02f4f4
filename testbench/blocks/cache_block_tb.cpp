// Block testbench of CacheBlock (tlm/cache_block.h): driver port -> CacheBlock
// -> Memory (or MemoryBus -> Memory); checked against a plain LRU reference.
//   hit / miss / eviction / write-back counts on a random stream (2-way,
//     direct-mapped and fully associative)
//   data integrity: every read returns the last write; an evicted dirty line
//     is in memory; flush() leaves memory equal to the written image and
//     the lines clean (a second flush writes nothing, later reads hit)
//   a whole-line write miss allocates without reading memory
//   timing: hit = port slot + hit_cycles; miss adds the memory time; a dirty
//     victim's write-back is booked on the bus before the fill
//   long lines (128 B) on 32-byte bus transactions: a miss moves the whole line
//     in 4 transactions, a sector write miss fetches the line, counts and data
//     follow the LRU reference at line granularity
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/cache_block.h"
#include "tlm/memory.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

// Plain true-LRU set-associative write-back cache: set = line number % sets.
struct RefLru {
    struct Line { uint64_t addr; bool dirty; uint64_t stamp; };
    uint32_t sets, ways, line;
    std::vector<std::vector<Line>> set;
    uint64_t clock = 0, hits = 0, misses = 0, evictions = 0, writebacks = 0;

    RefLru(uint32_t lines, uint32_t w, uint32_t line_bytes = 64)
        : sets(w ? lines / w : 1), ways(w ? w : lines), line(line_bytes), set(sets) {}
    // Returns true on a hit.
    bool access(uint64_t addr, bool write) {
        addr -= addr % line;
        auto& s = set[(addr / line) % sets];
        for (auto& l : s)
            if (l.addr == addr) {
                ++hits;
                l.stamp = ++clock;
                l.dirty = l.dirty || write;
                return true;
            }
        ++misses;
        if (s.size() == ways) {
            auto lru = std::min_element(s.begin(), s.end(),
                                        [](const Line& a, const Line& b) { return a.stamp < b.stamp; });
            ++evictions;
            if (lru->dirty) ++writebacks;
            s.erase(lru);
        }
        s.push_back({addr, write, ++clock});
        return false;
    }
    bool resident(uint64_t addr) const {
        addr -= addr % line;
        for (auto& l : set[(addr / line) % sets])
            if (l.addr == addr) return true;
        return false;
    }
    uint64_t dirty_lines() const {
        uint64_t n = 0;
        for (auto& s : set)
            for (auto& l : s) n += l.dirty;
        return n;
    }
    void clean() {
        for (auto& s : set)
            for (auto& l : s) l.dirty = false;
    }
};

CacheConfig cache_cfg(uint32_t kb, uint32_t ways, uint32_t hit, uint32_t line_bytes = 64) {
    CacheConfig c;
    c.size_kb = kb;
    c.ways = ways;
    c.hit_cycles = hit;
    c.line_bytes = line_bytes;
    return c;
}

// One port -> cache -> memory chain.
struct Chain : sc_module {
    MemPort port{"port"};
    CacheBlock cache;
    Memory mem;
    Chain(sc_module_name n, const CacheConfig& c, uint64_t mem_bytes, sc_time latency, bool timed)
        : sc_module(n), cache("cache", c, 1000.0, timed), mem("mem", mem_bytes, latency) {
        port.socket.bind(cache.target);
        cache.to_memory.bind(mem.target);
    }
};

}  // namespace

TEST(CacheBlockTb, CountsMatchPlainLruReference) {
    // 1 kB = 16 lines: 2-way (8 sets), direct-mapped (16 sets), fully associative.
    const uint32_t ways[3] = {2, 1, 0};
    const uint64_t kLines = 256;
    std::vector<std::unique_ptr<Chain>> chains;
    for (int i = 0; i < 3; ++i)
        chains.push_back(std::make_unique<Chain>(("chain" + std::to_string(i)).c_str(), cache_cfg(1, ways[i], 1),
                                                 kLines * 64, ns(20), true));
    std::vector<RefLru> ref;
    for (int i = 0; i < 3; ++i) ref.emplace_back(16, ways[i]);
    uint64_t read_misses[3] = {0, 0, 0};
    auto run = std::make_unique<Runner>("runner", [&] {
        std::mt19937_64 rng(12345);
        uint8_t line[64] = {};
        sc_time t = sc_time_stamp();
        for (int k = 0; k < 3000; ++k) {
            // Mostly a hot set of 24 lines (some reuse), sometimes anywhere.
            uint64_t l = (rng() % 10 < 7) ? rng() % 24 : rng() % kLines;
            bool write = rng() % 10 < 3;
            t += ns(1);
            for (int i = 0; i < 3; ++i) {
                bool hit = ref[size_t(i)].access(l * 64, write);
                if (!hit && !write) ++read_misses[i];
                Access a = write ? chains[size_t(i)]->port.write(l * 64, line, 64, t)
                                 : chains[size_t(i)]->port.read(l * 64, line, 64, t);
                EXPECT_EQ(a.status, tlm::TLM_OK_RESPONSE);
            }
        }
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    for (int i = 0; i < 3; ++i) {
        SCOPED_TRACE("ways=" + std::to_string(ways[i]));
        const CacheBlock& c = chains[size_t(i)]->cache;
        EXPECT_EQ(c.hits(), ref[size_t(i)].hits);
        EXPECT_EQ(c.misses(), ref[size_t(i)].misses);
        EXPECT_EQ(c.evictions(), ref[size_t(i)].evictions);
        EXPECT_EQ(c.writebacks(), ref[size_t(i)].writebacks);
        EXPECT_EQ(c.hits() + c.misses(), 3000u);
        // Memory sees one read per read miss and one write per write-back.
        EXPECT_EQ(chains[size_t(i)]->mem.reads(), read_misses[i]);
        EXPECT_EQ(chains[size_t(i)]->mem.writes(), ref[size_t(i)].writebacks);
        EXPECT_GT(ref[size_t(i)].evictions, 100u);  // the stream really exercises replacement
    }
    // Associativity matters on this stream: the three organisations differ.
    EXPECT_NE(ref[0].hits, ref[1].hits);
    EXPECT_NE(ref[0].hits, ref[2].hits);
}

TEST(CacheBlockTb, DataIntegrityThroughEvictionsAndFlush) {
    const uint64_t kLines = 64;  // 4x the cache
    auto ch = std::make_unique<Chain>("chain", cache_cfg(1, 2, 1), kLines * 64, ns(30), true);
    std::mt19937_64 rng(777);
    std::vector<uint8_t> image(kLines * 64);
    for (auto& v : image) v = uint8_t(rng());
    std::memcpy(ch->mem.data(), image.data(), image.size());
    RefLru ref(16, 2);
    uint64_t mismatches = 0, stale_in_memory = 0, dbg_mismatches = 0, checks = 0;
    uint64_t flush_writes = 0, dirty_before_flush = 0, second_flush_writes = 0;
    uint64_t reads_before_rereads = 0, hits_before_rereads = 0, resident_rereads = 0;
    sc_time flush_at, second_flush_ret;
    auto run = std::make_unique<Runner>("runner", [&] {
        sc_time t = sc_time_stamp();
        uint8_t buf[64];
        for (int k = 0; k < 4000; ++k) {
            uint64_t addr = (rng() % kLines) * 64;
            bool write = rng() % 10 < 4;
            t += ns(2);
            ref.access(addr, write);
            if (write) {
                for (auto& v : buf) v = uint8_t(rng());
                std::memcpy(&image[addr], buf, 64);
                ch->port.write(addr, buf, 64, t);
            } else {
                std::memset(buf, 0, 64);
                ch->port.read(addr, buf, 64, t);
                if (std::memcmp(buf, &image[addr], 64)) ++mismatches;
            }
            if (k % 97 == 0) {
                // Every line that is not cached must be up to date in memory.
                for (uint64_t l = 0; l < kLines; ++l) {
                    ++checks;
                    if (!ref.resident(l * 64) && std::memcmp(ch->mem.data() + l * 64, &image[l * 64], 64))
                        ++stale_in_memory;
                }
            }
        }
        dirty_before_flush = ref.dirty_lines();
        const uint64_t w0 = ch->mem.writes();
        flush_at = t + ns(10);
        ch->cache.flush(flush_at);
        flush_writes = ch->mem.writes() - w0;
        ref.clean();
        // Lines stay valid and clean: a second flush writes nothing, rereads hit.
        const uint64_t w1 = ch->mem.writes();
        second_flush_ret = ch->cache.flush(flush_at);
        second_flush_writes = ch->mem.writes() - w1;
        reads_before_rereads = ch->mem.reads();
        hits_before_rereads = ch->cache.hits();
        t = flush_at;
        for (uint64_t l = 0; l < kLines; ++l) {
            if (!ref.resident(l * 64)) continue;
            ++resident_rereads;
            t += ns(1);
            ch->port.read(l * 64, buf, 64, t);
            if (std::memcmp(buf, &image[l * 64], 64)) ++mismatches;
        }
        // Debug reads see the current data, cached or not (last: on this
        // model they touch the LRU state, see DISABLED_DebugReadDoesNotChangeReplacement).
        for (uint64_t l = 0; l < kLines; ++l) {
            ch->port.debug_read(l * 64, buf, 64);
            if (std::memcmp(buf, &image[l * 64], 64)) ++dbg_mismatches;
        }
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(stale_in_memory, 0u);
    EXPECT_EQ(dbg_mismatches, 0u);
    EXPECT_GT(checks, 0u);
    EXPECT_GT(ch->cache.writebacks(), 50u);  // evictions of dirty lines happened
    EXPECT_GT(dirty_before_flush, 0u);
    EXPECT_EQ(flush_writes, dirty_before_flush);
    EXPECT_EQ(0, std::memcmp(ch->mem.data(), image.data(), image.size())) << "memory after flush";
    EXPECT_EQ(second_flush_writes, 0u);
    EXPECT_EQ(second_flush_ret, flush_at);
    EXPECT_EQ(resident_rereads, 16u);
    EXPECT_EQ(ch->mem.reads(), reads_before_rereads);
    EXPECT_EQ(ch->cache.hits() - hits_before_rereads, resident_rereads);
    EXPECT_EQ(ch->cache.writebacks(), ref.writebacks + dirty_before_flush);
}

TEST(CacheBlockTb, WholeLineWriteMissDoesNotReadMemory) {
    auto ch = std::make_unique<Chain>("chain", cache_cfg(1, 2, 1), 64 * 64, ns(30), true);
    uint64_t reads_after_writes = ~uint64_t(0), reads_after_hits = ~uint64_t(0), reads_after_evict = ~uint64_t(0);
    uint64_t writes_after_evict = 0;
    std::vector<uint8_t> back(64);
    auto run = std::make_unique<Runner>("runner", [&] {
        uint8_t line[64];
        sc_time t = sc_time_stamp();
        // 16 distinct lines fill the cache exactly (8 sets x 2 ways), all write misses.
        for (uint64_t l = 0; l < 16; ++l) {
            std::memset(line, int(l + 1), 64);
            ch->port.write(l * 64, line, 64, t += ns(1));
        }
        reads_after_writes = ch->mem.reads();
        for (uint64_t l = 0; l < 16; ++l) ch->port.read(l * 64, back.data(), 64, t += ns(1));
        reads_after_hits = ch->mem.reads();
        // A write to line 16 (set 0) evicts the LRU dirty line 0: a write-back, still no read.
        std::memset(line, 0x77, 64);
        ch->port.write(16 * 64, line, 64, t += ns(1));
        reads_after_evict = ch->mem.reads();
        writes_after_evict = ch->mem.writes();
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    EXPECT_EQ(reads_after_writes, 0u);
    EXPECT_EQ(reads_after_hits, 0u);
    EXPECT_EQ(reads_after_evict, 0u);
    EXPECT_EQ(writes_after_evict, 1u);
    EXPECT_EQ(ch->cache.misses(), 17u);
    EXPECT_EQ(ch->cache.hits(), 16u);
    for (int i = 0; i < 64; ++i) EXPECT_EQ(ch->mem.data()[i], 1) << "written-back line 0, byte " << i;
    for (int i = 0; i < 64; ++i) EXPECT_EQ(back[size_t(i)], 16) << "line 15 read back, byte " << i;
}

namespace {

// Two caches with the same organisation: one straight on a Memory, one
// behind a MemoryBus with 4 ns slots (16 B/cycle at 1 GHz).
struct LatencyBench : sc_module {
    MemPort pd{"pd"}, pb{"pb"};
    CacheBlock direct, bused;
    Memory mem_d, mem_b;
    MemoryMap map;
    MemoryBus bus;
    LatencyBench(sc_module_name n, const CacheConfig& c, sc_time latency)
        : sc_module(n), direct("direct", c, 1000.0, true), bused("bused", c, 1000.0, true),
          mem_d("mem_d", 64 * 1024, latency), mem_b("mem_b", 64 * 1024, latency), map(),
          bus("bus", map, 64, 16, 1000.0, true) {
        pd.socket.bind(direct.target);
        direct.to_memory.bind(mem_d.target);
        pb.socket.bind(bused.target);
        bused.to_memory.bind(bus.clients);
        bus.to_memory.bind(mem_b.target);
    }
};

}  // namespace

TEST(CacheBlockTb, HitAndMissLatency) {
    // 1 kB direct-mapped (16 sets): lines 0 and 1024 conflict. hit_cycles 3 at
    // 1 GHz, memory latency 40 ns.
    auto b = std::make_unique<LatencyBench>("lat", cache_cfg(1, 1, 3), ns(40));
    std::vector<sc_time> got_d, got_b;
    auto seq = [](MemPort& p, std::vector<sc_time>& out) {
        uint8_t line[64] = {};
        out.push_back(p.read(0, line, 64, ns(10)).done);      // miss, empty set
        out.push_back(p.read(0, line, 64, ns(100)).done);     // hit
        out.push_back(p.read(64, line, 64, ns(110)).done);    // miss, set 1
        out.push_back(p.read(0, line, 64, ns(200)).done);     // hit
        out.push_back(p.read(64, line, 64, ns(200)).done);    // hit, port busy 1 cycle
        out.push_back(p.write(0, line, 64, ns(300)).done);    // write hit: line 0 dirty
        out.push_back(p.write(128, line, 64, ns(400)).done);  // whole-line write miss: no fetch
        out.push_back(p.read(1024, line, 64, ns(500)).done);  // miss, dirty victim line 0
    };
    auto run = std::make_unique<Runner>("runner", [&] {
        seq(b->pd, got_d);
        seq(b->pb, got_b);
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    // Straight on memory: miss = arrival + 40 + 3; hit = port slot start + 3;
    // the write-back is posted and does not delay the fill.
    const sc_time exp_d[8] = {ns(53), ns(103), ns(153), ns(203), ns(204), ns(303), ns(403), ns(543)};
    // Behind the bus: every memory access first books a 4 ns slot; the dirty
    // victim's write-back takes [500, 504), the fill [504, 508).
    const sc_time exp_b[8] = {ns(57), ns(103), ns(157), ns(203), ns(204), ns(303), ns(403), ns(551)};
    ASSERT_EQ(got_d.size(), 8u);
    ASSERT_EQ(got_b.size(), 8u);
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(got_d[size_t(i)], exp_d[i]) << "direct access " << i << ": " << str(got_d[size_t(i)]);
        EXPECT_EQ(got_b[size_t(i)], exp_b[i]) << "bused access " << i << ": " << str(got_b[size_t(i)]);
    }
    EXPECT_EQ(b->mem_d.reads(), 3u);
    EXPECT_EQ(b->mem_d.writes(), 1u);
    EXPECT_EQ(b->bus.transactions(), 4u);
}

TEST(CacheBlockTb, FunctionalModeHasNoDelay) {
    auto ch = std::make_unique<Chain>("chain", cache_cfg(1, 2, 5), 64 * 64, ns(30), false);
    std::vector<sc_time> done;
    auto run = std::make_unique<Runner>("runner", [&] {
        uint8_t line[64] = {};
        done.push_back(ch->port.read(0, line, 64, ns(7)).done);   // miss
        done.push_back(ch->port.read(0, line, 64, ns(7)).done);   // hit
        done.push_back(ch->port.write(64, line, 64, ns(7)).done);
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    for (auto& d : done) EXPECT_EQ(d, SC_ZERO_TIME) << str(d);
    EXPECT_EQ(ch->cache.misses(), 2u);
}

// A hit on a line whose fill is still on its way cannot complete before the
// fill does. Disabled: CacheBlock does not track in-flight fills (see report).
TEST(CacheBlockTb, HitOnLineStillBeingFilledWaitsForTheFill) {
    auto ch = std::make_unique<Chain>("chain", cache_cfg(1, 2, 1), 64 * 64, ns(100), true);
    sc_time miss_done, hit_done;
    auto run = std::make_unique<Runner>("runner", [&] {
        uint8_t line[64] = {};
        miss_done = ch->port.read(0, line, 64, ns(10)).done;  // data arrives at 10 + 100 + 1
        hit_done = ch->port.read(0, line, 64, ns(12)).done;   // same line, 2 ns later
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    EXPECT_EQ(miss_done, ns(111));
    EXPECT_GE(hit_done, miss_done) << "hit returned data at " << str(hit_done) << " before its fill arrived";
}

// Debug transport must have no side effects. Disabled: CacheBlock::transport_dbg
// uses CacheModel::lookup, which marks the line most recently used (see report).
TEST(CacheBlockTb, DebugReadDoesNotChangeReplacement) {
    // 1 kB 2-way: lines 0, 512 and 1024 all map to set 0.
    auto ch = std::make_unique<Chain>("chain", cache_cfg(1, 2, 1), 64 * 64, ns(30), true);
    uint64_t reads_before = 0, reads_after = 0;
    auto run = std::make_unique<Runner>("runner", [&] {
        uint8_t line[64] = {};
        sc_time t = sc_time_stamp();
        ch->port.read(0, line, 64, t += ns(1));     // miss
        ch->port.read(512, line, 64, t += ns(1));   // miss; LRU is now line 0
        ch->port.debug_read(0, line, 64);           // must not refresh line 0
        ch->port.read(1024, line, 64, t += ns(1));  // miss: evicts the LRU line, 0
        reads_before = ch->mem.reads();
        ch->port.read(512, line, 64, t += ns(1));   // still cached: hit
        reads_after = ch->mem.reads();
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    EXPECT_EQ(reads_after, reads_before) << "line 512 was evicted instead of the LRU line 0";
}

namespace {

// Port -> cache with 128-byte lines -> MemoryBus of 32-byte transactions -> Memory.
struct LongLineChain : sc_module {
    MemPort port{"port"};
    CacheBlock cache;
    MemoryMap map;
    MemoryBus bus;
    Memory mem;
    LongLineChain(sc_module_name n, const CacheConfig& c, uint64_t mem_bytes, sc_time latency)
        : sc_module(n), cache("cache", c, 1000.0, true, 32), map(), bus("bus", map, 32, 16, 1000.0, true),
          mem("mem", mem_bytes, latency) {
        port.socket.bind(cache.target);
        cache.to_memory.bind(bus.clients);
        bus.to_memory.bind(mem.target);
    }
};

}  // namespace

TEST(CacheBlockTb, LongLinesMoveWholeLinesInTransactions) {
    // 2 kB, 2-way, 128-byte lines: 16 lines in 8 sets. 32-byte transactions at
    // 16 B/cycle: 2 ns each, 4 a line. Memory latency 40 ns, hit 3 cycles.
    auto ch = std::make_unique<LongLineChain>("chain", cache_cfg(2, 2, 3, 128), 64 * 1024, ns(40));
    std::vector<sc_time> done;
    uint64_t reads_after_read_miss = 0, reads_after_hit = 0, reads_after_write_miss = 0;
    std::vector<uint8_t> half(64);
    auto run = std::make_unique<Runner>("runner", [&] {
        uint8_t s[64];
        std::memset(s, 0x5A, 64);
        std::memcpy(ch->mem.data() + 192, s, 64);  // the other half of line 128
        done.push_back(ch->port.read(0, s, 64, ns(10)).done);     // miss: 4 transactions
        reads_after_read_miss = ch->mem.reads();
        done.push_back(ch->port.read(64, s, 64, ns(100)).done);   // other sector of the line: hit
        reads_after_hit = ch->mem.reads();
        std::memset(s, 0x11, 64);
        done.push_back(ch->port.write(128, s, 64, ns(200)).done);  // sector write miss: fetches the line
        reads_after_write_miss = ch->mem.reads();
        ch->port.read(192, half.data(), 64, ns(300));  // the fetched half is the memory's
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    // Transactions [10,12) [12,14) [14,16) [16,18); the last returns at 18 + 40; + 3.
    EXPECT_EQ(done[0], ns(61)) << str(done[0]);
    EXPECT_EQ(done[1], ns(103)) << str(done[1]);
    EXPECT_EQ(done[2], ns(251)) << str(done[2]);
    EXPECT_EQ(reads_after_read_miss, 4u);
    EXPECT_EQ(reads_after_hit, 4u);
    EXPECT_EQ(reads_after_write_miss, 8u);
    for (auto v : half) EXPECT_EQ(v, 0x5A);
    EXPECT_EQ(ch->bus.transactions(), 8u);
}

TEST(CacheBlockTb, LongLinesCountsAndDataMatchReference) {
    const uint64_t kBytes = 8 * 1024;  // 64 lines of 128 B: 4x the cache
    auto ch = std::make_unique<LongLineChain>("chain", cache_cfg(2, 2, 1, 128), kBytes, ns(20));
    std::mt19937_64 rng(31337);
    std::vector<uint8_t> image(kBytes);
    for (auto& v : image) v = uint8_t(rng());
    std::memcpy(ch->mem.data(), image.data(), kBytes);
    RefLru ref(16, 2, 128);
    uint64_t mismatches = 0, stale = 0;
    auto run = std::make_unique<Runner>("runner", [&] {
        sc_time t = sc_time_stamp();
        uint8_t buf[64];
        for (int k = 0; k < 3000; ++k) {
            const uint64_t addr = (rng() % (kBytes / 64)) * 64;  // any 64-byte sector
            const bool write = rng() % 10 < 4;
            t += ns(1);
            ref.access(addr, write);
            if (write) {
                for (auto& v : buf) v = uint8_t(rng());
                std::memcpy(&image[addr], buf, 64);
                ch->port.write(addr, buf, 64, t);
            } else {
                ch->port.read(addr, buf, 64, t);
                mismatches += std::memcmp(buf, &image[addr], 64) != 0;
            }
            if (k % 101 == 0)
                for (uint64_t a = 0; a < kBytes; a += 128)
                    if (!ref.resident(a) && std::memcmp(ch->mem.data() + a, &image[a], 128)) ++stale;
        }
        ch->cache.flush(t);
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(stale, 0u);
    EXPECT_EQ(ch->cache.hits(), ref.hits);
    EXPECT_EQ(ch->cache.misses(), ref.misses);
    EXPECT_EQ(ch->cache.evictions(), ref.evictions);
    // Every miss (read or sector write) fetches a line: 4 transactions.
    EXPECT_EQ(ch->mem.reads(), ref.misses * 4);
    EXPECT_EQ(ch->bus.bytes(Stream::TileTable, false), ref.misses * 128);
    EXPECT_EQ(ch->mem.writes(), ch->cache.writebacks() * 4);
    EXPECT_EQ(0, std::memcmp(ch->mem.data(), image.data(), kBytes)) << "memory after flush";
}
