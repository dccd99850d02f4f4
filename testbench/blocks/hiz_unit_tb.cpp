// Block testbench of HizUnit (tlm/hiz_unit.h): tile driver -> HizUnit ->
// TileSink, with the HiZ cache and a Memory holding the coarse buffer behind
// to_cache. The coarse buffer is initialised here; the expected coarse entries
// are tracked plainly in the test from the tile sequence.
//   culled tiles are not forwarded; the rest arrive in order with the decision
//     coarse_test() gives on the expected entry
//   after a flush, memory holds the expected coarse entries (forward update)
//   stats and the decision log agree with the sequence
//   back-pressure: a slow consumer makes HiZ accept later tiles later (FIFO
//     depth + tiles in flight)
//   algorithm "none": every tile ambiguous, no coarse-buffer traffic
//   feedback: a message waits hiz.feedback_delay_tiles tiles (0, 3, 7)
//   PACKED ZMASK: tiles stay plain while the HiZ cache holds their line and
//     come back decoded (rounded outwards) after it was evicted
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/cache_block.h"
#include "tlm/hiz_unit.h"
#include "tlm/memory.h"
#include "tlm/system.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

TileGeometry hiz_geo(const Config& cfg) {
    return make_tile_geometry(cfg, 64, 32);  // 8 x 4 tiles at the default 8x8
}

// Driver socket -> HizUnit -> sink; HiZ cache -> memory behind it.
struct HizLane : sc_module {
    MemoryMap map;
    PipeInitiatorSocket<TileTxn> drive{"drive"};
    PipeInitiatorSocket<FeedbackTxn> feedback{"feedback"};
    HizUnit hiz;
    CacheBlock cache;
    Memory mem;
    TileSink sink{"sink"};
    HizLane(sc_module_name n, const Config& cfg, sc_time mem_latency)
        : sc_module(n), map(hiz_geo(cfg)), hiz("hiz", cfg, map),
          cache("hiz_cache", cfg.cache.hiz, cfg.timing.clock_mhz, cfg.timed()),
          mem("mem", map.end, mem_latency) {
        drive.bind(hiz.tiles_in);
        feedback.bind(hiz.feedback_in);
        hiz.tiles_out.bind(sink.in);
        hiz.to_cache.bind(cache.target);
        cache.to_memory.bind(mem.target);
    }
    void set_entry(uint64_t tile, CoarseEntry e) {
        std::memcpy(mem.data() + map.hiz_addr(tile), &e.zmin_key, 4);
        std::memcpy(mem.data() + map.hiz_addr(tile) + 4, &e.zmax_key, 4);
    }
    CoarseEntry entry(uint64_t tile) const {
        CoarseEntry e;
        std::memcpy(&e.zmin_key, mem.data() + map.hiz_addr(tile), 4);
        std::memcpy(&e.zmax_key, mem.data() + map.hiz_addr(tile) + 4, 4);
        return e;
    }
};

// The tile stream: each tile has its own setup and coverage (stable storage).
struct TileStream {
    std::vector<TriangleSetup> setup;
    std::vector<TileCoverage> cov;
    std::vector<TileTxn> txn;
    void add(uint32_t tile, CompareFunc f, bool write, uint32_t lo, uint32_t hi, bool full) {
        TriangleSetup s{};
        s.state.compare = f;
        s.state.depth_write = write;
        s.state.cull = CullMode::None;
        TileCoverage c{};
        c.zmin_key = lo;
        c.zmax_key = hi;
        c.full = full;
        c.covered = full ? 256 : 100;
        setup.push_back(s);
        cov.push_back(c);
        TileTxn t;
        t.tile_index = tile;
        t.triangle_id = uint32_t(txn.size());
        txn.push_back(t);
    }
    void link() {
        for (size_t i = 0; i < txn.size(); ++i) {
            txn[i].setup = &setup[i];
            txn[i].cov = &cov[i];
        }
    }
};

constexpr uint32_t kFar = 0xFFFFFF;  // unorm24 clear key

}  // namespace

TEST(HizUnitTb, ForwardDecisionsAndCoarseUpdates) {
    Config cfg;
    cfg.hiz.algorithm = "forward";
    cfg.timing.mode = "lt";
    cfg.depth.format = DepthFormat::Unorm24;
    auto lane = std::make_unique<HizLane>("lane", cfg, ns(60));
    const uint64_t tiles = lane->map.tile_count;
    ASSERT_EQ(tiles, 32u);

    // Coarse buffer: cleared, except tiles 3 and 5 as if something was drawn.
    std::vector<CoarseEntry> expect(tiles, CoarseEntry{kFar, kFar});
    expect[3] = {0x800000, 0x800000};
    expect[5] = {0x200000, 0x600000};
    for (uint64_t i = 0; i < tiles; ++i) lane->set_entry(i, expect[i]);

    // Half a back-to-front stream (each tile in front of what came before:
    // passes), half random (culls and ambiguous), on tiles 0..7 and 20.
    TileStream s;
    std::mt19937 rng(2024);
    const int N = 400;
    for (int k = 0; k < N; ++k) {
        uint32_t tile = (rng() % 9 == 8) ? 20u : rng() % 8;
        uint32_t lo, hi;
        if (rng() % 2) {
            uint32_t centre = uint32_t(double(kFar) * (1.0 - double(k) / N) * 0.98);
            lo = centre > 0x2000 ? centre - 0x2000 : 0;
            hi = centre + uint32_t(rng() % 0x1000);
        } else {
            lo = rng() % kFar;
            hi = std::min<uint32_t>(kFar, lo + rng() % 0x400000);
        }
        uint32_t r = rng() % 10;
        CompareFunc f = r < 6 ? CompareFunc::Less : r < 8 ? CompareFunc::LessEqual : CompareFunc::Greater;
        bool write = rng() % 10 != 0;
        s.add(tile, f, write, lo, hi, rng() % 10 < 3);
    }
    s.link();

    // Expected, plainly: decision from the current expected entry, then the
    // forward update of a tile that was not culled.
    std::vector<CoarseDecision> dec(N);
    std::vector<uint32_t> culls(tiles, 0);
    uint64_t n_cull = 0, n_pass = 0, n_amb = 0, n_updates = 0, plain_disagree = 0;
    for (int k = 0; k < N; ++k) {
        const TileTxn& t = s.txn[size_t(k)];
        const TriangleSetup& st = s.setup[size_t(k)];
        const TileCoverage& c = s.cov[size_t(k)];
        CoarseEntry& e = expect[t.tile_index];
        dec[size_t(k)] = coarse_test(st.state.compare, e, c.zmin_key, c.zmax_key);
        // The same decision written out for these three functions.
        CoarseDecision plain = CoarseDecision::Ambiguous;
        switch (st.state.compare) {
            case CompareFunc::Less:
                plain = c.zmin_key >= e.zmax_key ? CoarseDecision::Cull
                        : c.zmax_key < e.zmin_key ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
                break;
            case CompareFunc::LessEqual:
                plain = c.zmin_key > e.zmax_key ? CoarseDecision::Cull
                        : c.zmax_key <= e.zmin_key ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
                break;
            default:  // Greater
                plain = c.zmax_key <= e.zmin_key ? CoarseDecision::Cull
                        : c.zmin_key > e.zmax_key ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
                break;
        }
        plain_disagree += plain != dec[size_t(k)];
        if (dec[size_t(k)] == CoarseDecision::Cull) {
            ++n_cull;
            ++culls[t.tile_index];
            continue;
        }
        (dec[size_t(k)] == CoarseDecision::Pass ? n_pass : n_amb)++;
        CoarseEntry u = e;
        if (st.state.depth_write) {
            if (st.state.compare == CompareFunc::Greater) {
                u.zmax_key = std::max(u.zmax_key, c.zmax_key);
                if (c.full) u.zmin_key = std::max(u.zmin_key, c.zmin_key);
            } else {
                u.zmin_key = std::min(u.zmin_key, c.zmin_key);
                if (c.full) u.zmax_key = std::min(u.zmax_key, c.zmax_key);
            }
        }
        if (u.zmin_key != e.zmin_key || u.zmax_key != e.zmax_key) ++n_updates;
        e = u;
    }
    ASSERT_EQ(plain_disagree, 0u);
    ASSERT_GT(n_cull, 20u);
    ASSERT_GT(n_pass, 20u);
    ASSERT_GT(n_amb, 20u);

    std::vector<CoarseDecisionRecord> log;
    lane->hiz.record_decisions(&log);
    std::vector<sc_time> accepted;
    auto run = std::make_unique<Runner>("runner", [&] {
        sc_time t = sc_time_stamp();
        for (int k = 0; k < N; ++k) {
            t += ns(1);
            if (k % 50 == 25) {
                // Exact bounds that would tighten the entry: FORWARD ignores feedback.
                FeedbackTxn f;
                f.msg = {s.txn[size_t(k)].tile_index, 0x10, 0x20, 0};
                sc_time fd = t - sc_time_stamp();
                lane->feedback.send(f, fd);
            }
            sc_time d = t - sc_time_stamp();
            lane->drive.send(s.txn[size_t(k)], d);
            t = max_t(t, sc_time_stamp() + d);
            accepted.push_back(sc_time_stamp() + d);
        }
        lane->cache.flush(max_t(t, lane->hiz.last_retire()));
    });
    sc_start();
    ASSERT_TRUE(run->finished);

    // Forwarded: exactly the tiles not culled, in order, with their decision.
    const auto& got = lane->sink.got;
    size_t j = 0;
    for (int k = 0; k < N; ++k) {
        if (dec[size_t(k)] == CoarseDecision::Cull) continue;
        ASSERT_LT(j, got.size());
        EXPECT_EQ(got[j].txn.triangle_id, uint32_t(k));
        EXPECT_EQ(got[j].txn.tile_index, s.txn[size_t(k)].tile_index);
        EXPECT_EQ(got[j].txn.decision, dec[size_t(k)]) << "tile " << k << ": got "
                                                     << decision_name(got[j].txn.decision) << ", expected "
                                                     << decision_name(dec[size_t(k)]);
        EXPECT_EQ(got[j].cov.zmin_key, s.cov[size_t(k)].zmin_key);
        ++j;
    }
    EXPECT_EQ(got.size(), n_pass + n_amb);
    ASSERT_EQ(log.size(), size_t(N));
    for (int k = 0; k < N; ++k) {
        EXPECT_EQ(log[size_t(k)].triangle_id, uint32_t(k));
        EXPECT_EQ(log[size_t(k)].decision, dec[size_t(k)]) << k;
    }
    EXPECT_EQ(lane->hiz.culls_per_tile(), culls);
    nlohmann::json st;
    lane->hiz.report(st);
    EXPECT_EQ(st["hiz.tiles_tested"], N);
    EXPECT_EQ(st["hiz.tiles_culled"], n_cull);
    EXPECT_EQ(st["hiz.tiles_passed"], n_pass);
    EXPECT_EQ(st["hiz.tiles_ambiguous"], n_amb);
    EXPECT_EQ(st["hiz.coarse_updates"], n_updates);
    EXPECT_EQ(st["hiz.feedback_messages"], 8);
    EXPECT_DOUBLE_EQ(st["hiz.culled_16"].get<double>(), double(n_cull) * 256.0 / 16.0);
    // The coarse buffer in memory after the flush.
    for (uint64_t i = 0; i < tiles; ++i) {
        CoarseEntry m = lane->entry(i);
        EXPECT_EQ(m.zmin_key, expect[i].zmin_key) << "tile " << i;
        EXPECT_EQ(m.zmax_key, expect[i].zmax_key) << "tile " << i;
    }
    // Accept times never go backwards.
    for (size_t k = 1; k < accepted.size(); ++k) EXPECT_GE(accepted[k], accepted[k - 1]);
}

TEST(HizUnitTb, SlowConsumerBackPressuresTheInput) {
    Config cfg;
    cfg.hiz.algorithm = "forward";
    cfg.hiz.latency_cycles = 3;  // 4 tiles in flight
    cfg.raster.fifo_depth = 2;
    const size_t F = 2, IF = 4;
    const sc_time P = ns(50);
    auto fast = std::make_unique<HizLane>("fast", cfg, ns(2));
    auto slow = std::make_unique<HizLane>("slow", cfg, ns(2));
    slow->sink.accept_at = min_interval(P);
    for (auto* l : {fast.get(), slow.get()})
        for (uint64_t i = 0; i < l->map.tile_count; ++i) l->set_entry(i, {kFar, kFar});
    // Always-pass tiles without writes: every tile is forwarded, no updates.
    TileStream s;
    const int N = 24;
    for (int k = 0; k < N; ++k) s.add(uint32_t(k % 8), CompareFunc::Always, false, 0x100, 0x200, true);
    s.link();
    std::vector<sc_time> acc_fast, acc_slow, arr_fast;
    auto drive = [&](HizLane& l, std::vector<sc_time>& acc, std::vector<sc_time>* arr) {
        sc_time t = sc_time_stamp();
        for (int k = 0; k < N; ++k) {
            TileTxn txn = s.txn[size_t(k)];
            if (arr) arr->push_back(t);
            sc_time d = t - sc_time_stamp();
            l.drive.send(txn, d);
            acc.push_back(sc_time_stamp() + d);
            t = sc_time_stamp() + d + ns(1);  // the next tile one cycle after this one left
        }
    };
    auto run = std::make_unique<Runner>("runner", [&] {
        drive(*fast, acc_fast, &arr_fast);
        drive(*slow, acc_slow, nullptr);
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    ASSERT_EQ(fast->sink.got.size(), size_t(N));
    ASSERT_EQ(slow->sink.got.size(), size_t(N));
    for (int k = 1; k < N; ++k) {
        EXPECT_GE(acc_slow[size_t(k)], acc_slow[size_t(k - 1)]);
        EXPECT_GE(acc_fast[size_t(k)], acc_fast[size_t(k - 1)]);
    }
    // A fast consumer: HiZ takes each tile within a few cycles of its arrival.
    for (int k = 0; k < N; ++k) EXPECT_LE(acc_fast[size_t(k)], arr_fast[size_t(k)] + ns(10)) << k;
    // The slow sink takes one tile every P.
    const auto& sg = slow->sink.got;
    for (int k = 1; k < N; ++k) EXPECT_EQ(sg[size_t(k)].accepted, sg[0].accepted + P * double(k)) << k;
    // Tile k enters HiZ's FIFO when tile k - F issues, which needs tile
    // k - F - IF to have left: HiZ's accept time grows with the sink's.
    for (size_t k = F + IF; k < size_t(N); ++k) {
        EXPECT_GE(acc_slow[k], sg[k - F - IF].accepted) << k;
        EXPECT_EQ(acc_slow[k], sg[k - F - IF].accepted) << k << ": " << str(acc_slow[k]);
    }
    EXPECT_GT(acc_slow.back(), acc_fast.back() + P * double(N - int(F + IF) - 2));
}

TEST(HizUnitTb, NoneAlgorithmForwardsAllWithoutCoarseTraffic) {
    Config cfg;
    cfg.hiz.algorithm = "none";
    cfg.timing.mode = "functional";
    auto lane = std::make_unique<HizLane>("lane", cfg, ns(60));
    TileStream s;
    // Would be culled by FORWARD against a cleared entry: lo >= far.
    for (int k = 0; k < 10; ++k) s.add(uint32_t(k), CompareFunc::Less, true, kFar, kFar, true);
    s.add(3, CompareFunc::Never, true, 0, 1, true);
    s.link();
    std::vector<sc_time> acc;
    auto run = std::make_unique<Runner>("runner", [&] {
        for (auto& t : s.txn) {
            sc_time d = ns(5);
            lane->drive.send(t, d);
            acc.push_back(d);
        }
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    ASSERT_EQ(lane->sink.got.size(), s.txn.size());
    for (size_t k = 0; k < s.txn.size(); ++k) {
        EXPECT_EQ(lane->sink.got[k].txn.decision, CoarseDecision::Ambiguous);
        EXPECT_EQ(lane->sink.got[k].txn.triangle_id, uint32_t(k));
        EXPECT_EQ(lane->sink.got[k].arrival, SC_ZERO_TIME);  // functional: no time
        EXPECT_EQ(acc[k], SC_ZERO_TIME);
    }
    EXPECT_EQ(lane->cache.hits() + lane->cache.misses(), 0u);
    EXPECT_EQ(lane->mem.reads() + lane->mem.writes(), 0u);
    nlohmann::json st;
    lane->hiz.report(st);
    EXPECT_EQ(st["hiz.tiles_ambiguous"], s.txn.size());
    EXPECT_EQ(st["hiz.coarse_updates"], 0);
}

// hiz.feedback_delay_tiles: a feedback message is applied only once N more
// tiles have passed HiZ (Paper IV Fig. 7's FIFO), here with no time latency
// (functional). Tile 0's entry is [0x100, far]; the message says its exact
// zmax is 0x1000, so a triangle at [0x2000, 0x3000] on tile 0 is culled only
// after the message was applied. Probes on tile 0 are interleaved with
// filler tiles on tile 9 (cleared: all ambiguous and none updates zmax).
namespace {
void feedback_delay_case(uint64_t N) {
    {
        Config cfg;
        cfg.hiz.algorithm = "feedback";
        cfg.timing.mode = "functional";
        cfg.hiz.feedback_delay_tiles = N;
        cfg.depth.format = DepthFormat::Unorm24;
        auto lane = std::make_unique<HizLane>(("lane" + std::to_string(N)).c_str(), cfg, ns(60));
        for (uint64_t i = 0; i < lane->map.tile_count; ++i) lane->set_entry(i, CoarseEntry{kFar, kFar});
        lane->set_entry(0, CoarseEntry{0x100, kFar});
        TileStream s;
        const int M = 12;  // after the message: M tiles, alternating probe (tile 0) and filler (tile 9)
        for (int k = 0; k < M; ++k) {
            if (k % 2 == 0) s.add(0, CompareFunc::Less, false, 0x2000, 0x3000, false);  // probe, no write
            else s.add(9, CompareFunc::Less, false, 0x10, 0x20, false);                // filler
        }
        s.link();
        std::vector<CoarseDecisionRecord> log;
        lane->hiz.record_decisions(&log);
        auto run = std::make_unique<Runner>(("runner" + std::to_string(N)).c_str(), [&] {
            FeedbackTxn f;
            f.msg = {0, 0x100, 0x1000, 0};
            sc_time d = SC_ZERO_TIME;
            lane->feedback.send(f, d);
            for (int k = 0; k < M; ++k) {
                sc_time dd = SC_ZERO_TIME;
                lane->drive.send(s.txn[size_t(k)], dd);
            }
        });
        sc_start();
        ASSERT_TRUE(run->finished);
        ASSERT_EQ(log.size(), size_t(M));
        // Tile k (0-based, after the message) sees it iff k >= N.
        for (int k = 0; k < M; k += 2) {
            CoarseDecision want = uint64_t(k) >= N ? CoarseDecision::Cull : CoarseDecision::Ambiguous;
            EXPECT_EQ(log[size_t(k)].decision, want) << "N = " << N << ", tile " << k;
        }
        nlohmann::json st;
        lane->hiz.report(st);
        EXPECT_EQ(st["hiz.feedback_applied"], 1);
        EXPECT_EQ(st["hiz.feedback_pending_at_end"], 0);
    }
}
}  // namespace

// SystemC elaborates once a process: one delay per test.
TEST(HizUnitTb, FeedbackDelay0TilesAppliesAtOnce) { feedback_delay_case(0); }
TEST(HizUnitTb, FeedbackDelay3TilesAppliesAfter3) { feedback_delay_case(3); }
TEST(HizUnitTb, FeedbackDelay7TilesAppliesAfter7) { feedback_delay_case(7); }

// PACKED ZMASK cache model: while the HiZ cache holds a line, its tiles stay
// plain (32-bit bounds); once evicted, they come back decoded from the packed
// 64 B line (4e11m bounds rounded outwards). Tile 0 is covered whole at depth
// key Z, which 4e11m cannot represent: a probe at [Z, Z + 10] (Less) is culled
// against the plain zmax = Z, and no longer after 20 other lines have pushed
// line 0 out of a 16-line cache.
TEST(HizUnitTb, PackedTilesStayPlainWhileCachedAndDecodeAfterEviction) {
    Config cfg;
    cfg.hiz.algorithm = "packed_zmask";
    cfg.timing.mode = "functional";
    cfg.depth.format = DepthFormat::Unorm24;
    cfg.cache.hiz = CacheConfig{1, 0, 1, 64};  // 16 lines, fully associative, LRU
    const uint32_t Z = 0x123457;
    ASSERT_GT(unpack_key_up(DepthFormat::Unorm24, pack_key_up(DepthFormat::Unorm24, Z)), Z) << "Z must round";
    const TileGeometry geo = make_tile_geometry(cfg, 256, 64);  // 32 x 8 tiles, 2 tiles a packed line
    struct Lane : sc_module {
        MemoryMap map;
        PipeInitiatorSocket<TileTxn> drive{"drive"};
        PipeInitiatorSocket<FeedbackTxn> feedback{"feedback"};
        HizUnit hiz;
        CacheBlock cache;
        Memory mem;
        TileSink sink{"sink"};
        Lane(sc_module_name n, const Config& c, const TileGeometry& g)
            : sc_module(n), map(g, HizUnit::coarse_bytes_per_tile(c)), hiz("hiz", c, map),
              cache("hiz_cache", HizUnit::cache_config(c), c.timing.clock_mhz, c.timed()),
              mem("mem", map.end, ns(60)) {
            drive.bind(hiz.tiles_in);
            feedback.bind(hiz.feedback_in);
            hiz.tiles_out.bind(sink.in);
            hiz.to_cache.bind(cache.target);
            cache.to_memory.bind(mem.target);
            hiz.fast_clear(mem.data());
            hiz.set_cache_residency([this](uint64_t a) { CacheModel::Slot s; return cache.model().find(a, s); });
        }
    };
    auto lane = std::make_unique<Lane>("plane", cfg, geo);
    ASSERT_EQ(lane->map.hiz_bytes, 32u);
    TileStream s;
    auto full = [&] { for (int i = 0; i < 256; ++i) s.cov.back().mask.set(i); };
    s.add(0, CompareFunc::Less, true, Z, Z, true);  // occluder: the whole tile at Z
    full();
    s.add(0, CompareFunc::Less, false, Z, Z + 10, true);  // probe while line 0 is cached
    full();
    for (uint32_t k = 1; k <= 20; ++k) {  // tiles 2k: 20 other packed lines
        s.add(2 * k, CompareFunc::Less, false, 0x10, 0x20, true);
        full();
    }
    s.add(0, CompareFunc::Less, false, Z, Z + 10, true);  // probe after eviction
    full();
    s.link();
    std::vector<CoarseDecisionRecord> log;
    lane->hiz.record_decisions(&log);
    auto run = std::make_unique<Runner>("prunner", [&] {
        for (auto& t : s.txn) {
            sc_time d = SC_ZERO_TIME;
            lane->drive.send(t, d);
        }
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    ASSERT_EQ(log.size(), s.txn.size());
    EXPECT_EQ(log[1].decision, CoarseDecision::Cull) << "plain zmax = Z while cached";
    EXPECT_EQ(log.back().decision, CoarseDecision::Ambiguous) << "packed zmax > Z after the eviction";
    nlohmann::json st;
    lane->hiz.report(st);
    EXPECT_EQ(st["hiz.packed_line_decodes"].get<uint64_t>(), 22u);  // line 0 twice, 20 others once
    EXPECT_EQ(lane->cache.misses(), 22u);
}
