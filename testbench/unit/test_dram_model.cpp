// DRAM timing model: latencies from the timing figures computed plainly here,
// refresh overhead, peak bandwidth, tFAW, tWTR / tRTW turnarounds, the
// order-independent reservation and a randomised invariant check.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "rtl_models/dram_model.h"
#include "rtl_models/errors.h"

using namespace stochz;

namespace {

constexpr double kNs = 1000.0;  // ps per ns

// Address of (row, bank, column, channel) under "row:bank:column:channel".
uint64_t addr_of(const DramConfig& c, uint64_t row, uint32_t bank, uint32_t col, uint32_t ch = 0) {
    uint64_t cols = c.timing.row_bytes / c.request_bytes;
    return (((row * c.timing.banks + bank) * cols + col) * c.channels + ch) * c.request_bytes;
}

double lat_ns(DramModel& m, uint64_t addr, bool write, uint64_t at, DramAccessInfo* info = nullptr) {
    return double(m.access(addr, write, at, info) - at) / kNs;
}

DramTiming no_refresh(DramTiming t) {
    t.tREFI = 0;
    return t;
}

}  // namespace

TEST(DramModel, Ddr4_2400RowHitClosedConflict) {
    DramConfig c = DramConfig::from(DramTiming::DDR4_2400());
    DramModel m(c);
    const double tck = 0.833, cl = 16 * tck, rcd = 16 * tck, rp = 16 * tck, burst = 8 / 2 * tck;
    DramAccessInfo i;
    double closed = lat_ns(m, addr_of(c, 5, 3, 0), false, 0, &i);
    EXPECT_EQ(i.result, DramRowResult::Closed);
    double hit = lat_ns(m, addr_of(c, 5, 3, 9), false, 1'000'000, &i);
    EXPECT_EQ(i.result, DramRowResult::Hit);
    double conflict = lat_ns(m, addr_of(c, 6, 3, 9), false, 2'000'000, &i);
    EXPECT_EQ(i.result, DramRowResult::Conflict);
    EXPECT_NEAR(hit, cl + burst, 1e-9);
    EXPECT_NEAR(closed, rcd + cl + burst, 1e-9);
    EXPECT_NEAR(conflict, rp + rcd + cl + burst, 1e-9);
    EXPECT_NEAR(hit, 16.7, 0.05);  // issue 6 figures
    EXPECT_NEAR(closed, 30.0, 0.05);
    EXPECT_NEAR(conflict, 43.3, 0.05);
    DramStats s = m.stats();
    EXPECT_EQ(s.reads, 3u);
    EXPECT_EQ(s.row_hits, 1u);
    EXPECT_EQ(s.row_misses, 1u);
    EXPECT_EQ(s.row_conflicts, 1u);
}

TEST(DramModel, Hbm2IssueFigures) {
    DramConfig c = DramConfig::from(DramTiming::HBM2());
    DramModel m(c);
    EXPECT_EQ(m.access(addr_of(c, 1, 2, 0), false, 0), 31'000u);
    EXPECT_EQ(m.access(addr_of(c, 1, 2, 1), false, 1'000'000), 1'000'000u + 19'000u);
    EXPECT_EQ(m.access(addr_of(c, 2, 2, 1), false, 2'000'000), 2'000'000u + 45'000u);
}

TEST(DramModel, PresetLatenciesFollowTheirTimings) {
    struct Row { DramTiming t; int64_t hit, closed, conflict; };
    // Figures computed by hand: CL + data, + tRCD, + tRP (see docs/DRAM.md).
    const std::vector<Row> rows = {
        {DramTiming::DDR4_2400(), 20 * 833, 36 * 833, 52 * 833},
        {DramTiming::LPDDR4_3200(), 17'500 + 10'000, 18'000 + 27'500, 18'000 + 45'500},
        {DramTiming::GDDR6_16G(), 14'000 + 2'000, 15'000 + 16'000, 15'000 + 31'000},
        {DramTiming::HBM2(), 19'000, 31'000, 45'000},
        {DramTiming::HBM2_14_14_14(), 18'000, 32'000, 46'000},
    };
    for (const Row& r : rows) {
        SCOPED_TRACE(r.t.name);
        EXPECT_EQ(r.t.hit_ps(), r.hit);
        EXPECT_EQ(r.t.closed_ps(), r.closed);
        EXPECT_EQ(r.t.conflict_ps(), r.conflict);
        DramConfig c = DramConfig::from(r.t);
        DramModel m(c);
        EXPECT_EQ(int64_t(m.access(addr_of(c, 1, 0, 0), false, 0)), r.closed);
        EXPECT_EQ(int64_t(m.access(addr_of(c, 1, 0, 1), false, 500'000) - 500'000), r.hit);
        EXPECT_EQ(int64_t(m.access(addr_of(c, 2, 0, 1), false, 1'000'000) - 1'000'000), r.conflict);
    }
}

TEST(DramModel, AddressMappingWorkedExample) {
    // docs/DRAM.md: DDR4-2400, 2 channels, 16 banks, 8 KB rows (128 lines):
    // [5:0] offset, [6] channel, [13:7] column, [17:14] bank, [..18] row.
    DramConfig c = DramConfig::from(DramTiming::DDR4_2400(), 2);
    DramModel m(c);
    DramAddress a = m.decode(0x12345678);
    EXPECT_EQ(a.channel, 1u);
    EXPECT_EQ(a.column, 44u);
    EXPECT_EQ(a.bank, 1u);
    EXPECT_EQ(a.bank_group, 1u);
    EXPECT_EQ(a.row, 1165u);
    EXPECT_EQ(m.decode(0x40).channel, 1u);  // consecutive lines alternate channels
    EXPECT_EQ(m.decode(0x80).column, 1u);

    c.mapping = "row:column:bank:channel";
    DramModel m2(c);
    a = m2.decode(0x12345678);  // [6] channel, [10:7] bank, [17:11] column
    EXPECT_EQ(a.channel, 1u);
    EXPECT_EQ(a.bank, 0xCu);
    EXPECT_EQ(a.column, 10u);
    EXPECT_EQ(a.row, 1165u);

    c.mapping = "row:bank:column:channel";
    c.xor_bank = true;
    DramModel m3(c);
    EXPECT_EQ(m3.decode(0x12345678).bank, (1u ^ 1165u) & 15u);

    c.mapping = "bank:row:column:channel";
    EXPECT_THROW(DramModel{c}, InputError);
    c.mapping = "row:bank:column";
    EXPECT_THROW(DramModel{c}, InputError);
}

TEST(DramModel, PeakStreamingBandwidth) {
    struct P { DramTiming t; uint32_t channels; };
    for (const P& p : {P{DramTiming::DDR4_2400(), 2}, P{DramTiming::LPDDR4_3200(), 4},
                       P{DramTiming::GDDR6_16G(), 8}, P{DramTiming::HBM2(), 16}}) {
        SCOPED_TRACE(p.t.name);
        DramConfig c = DramConfig::from(no_refresh(p.t), p.channels);
        c.mapping = "row:column:bank:channel";  // line-interleaved channels, then banks
        DramModel m(c);
        const uint64_t n = 20000;
        uint64_t last = 0;
        for (uint64_t i = 0; i < n; ++i) last = std::max(last, m.access(i * 64, false, 0));
        double bw = double(n * 64) / (double(last) * 1e-12);
        double peak = double(p.channels) * p.t.bus_bits / 8 * p.t.beats_per_tck * 1e12 / double(p.t.tCK);
        EXPECT_DOUBLE_EQ(peak, m.peak_bytes_per_s());
        EXPECT_LE(bw, peak * 1.0001);
        EXPECT_GE(bw, peak * 0.97);
        EXPECT_GE(m.stats().row_hits, n - n / 8);
    }
}

TEST(DramModel, AllBankRefreshCostsTrfcOverTrefi) {
    // One bank, one row, a saturating stream: throughput drops by tRFC/tREFI.
    auto run = [](DramTiming t, DramStats* st) {
        DramConfig c = DramConfig::from(t);
        DramModel m(c);
        uint64_t last = 0;
        for (uint32_t i = 0; i < 50000; ++i) last = std::max(last, m.access(addr_of(c, 7, 2, i % 128), false, 0));
        if (st) *st = m.stats();
        return double(last);
    };
    DramTiming t = DramTiming::DDR4_2400();
    DramStats s;
    double with = run(t, &s), without = run(no_refresh(t), nullptr);
    double loss = 1.0 - without / with;
    double expected = double(t.tRFC) / double(t.tREFI);  // 350 / 7800 = 4.5 %
    EXPECT_NEAR(loss, expected, 0.005);
    EXPECT_NEAR(double(s.refreshes), with / double(t.tREFI), 1.0);
    EXPECT_EQ(s.refresh_closures, s.row_misses - 1);  // every refresh reopens the row
    EXPECT_NEAR(double(s.refresh_closures), double(s.refreshes), 1.0);
}

TEST(DramModel, RefreshBlocksBanksAndClosesRows) {
    DramTiming t = DramTiming::DDR4_2400();
    DramConfig c = DramConfig::from(t);
    DramModel m(c);
    m.access(addr_of(c, 3, 0, 0), false, 0);  // opens row 3 of bank 0
    const int64_t start = t.tREFI - t.tRP, end = t.tREFI + t.tRFC;  // first window
    DramAccessInfo i;
    // Arrives inside the window: waits for its end, then the row is closed.
    uint64_t done = m.access(addr_of(c, 3, 0, 1), false, uint64_t(start + 10'000), &i);
    EXPECT_TRUE(i.closed_by_refresh);
    EXPECT_EQ(i.result, DramRowResult::Closed);
    EXPECT_EQ(int64_t(i.act_ps), end);
    EXPECT_EQ(int64_t(done), end + t.tRCD + t.tCL + t.burst_ps());
    // A request to another closed bank during the window waits too.
    done = m.access(addr_of(c, 1, 5, 0), false, uint64_t(start + 1), &i);
    EXPECT_GE(int64_t(i.act_ps), end);
}

TEST(DramModel, FourActivateWindow) {
    DramTiming t = DramTiming::DDR4_2400();
    DramConfig c = DramConfig::from(no_refresh(t));
    DramModel m(c);
    // Eight activates to banks 0..7 (bank group = bank % 4), all at time 0.
    std::vector<int64_t> act(8);
    for (int k = 0; k < 8; ++k) {
        int64_t e = 0;
        if (k >= 1) e = std::max(e, act[k - 1] + t.tRRD_S);
        if (k >= 4) e = std::max({e, act[k - 4] + t.tRRD_L, act[k - 4] + t.tFAW});
        act[k] = e;
    }
    EXPECT_EQ(act[4], t.tFAW);  // 26 tCK = 21.66 ns, not 4 * tRRD_S = 13.3 ns
    for (int k = 0; k < 8; ++k) {
        DramAccessInfo i;
        uint64_t done = m.access(addr_of(c, 1, uint32_t(k), 0), false, 0, &i);
        EXPECT_EQ(int64_t(i.act_ps), act[k]) << k;
        EXPECT_EQ(int64_t(done), act[k] + t.tRCD + t.tCL + t.burst_ps()) << k;
    }
    for (int k = 0; k + 4 < 8; ++k) EXPECT_GE(act[k + 4] - act[k], t.tFAW);

    t.tFAW = 0;  // without the window the fifth ACT follows tRRD_S
    DramModel m2(DramConfig::from(no_refresh(t)));
    DramAccessInfo i;
    for (int k = 0; k < 5; ++k) m2.access(addr_of(c, 1, uint32_t(k), 0), false, 0, &i);
    EXPECT_EQ(int64_t(i.act_ps), 4 * t.tRRD_S);
}

TEST(DramModel, WriteToReadAndReadToWriteTurnaround) {
    DramTiming t = DramTiming::DDR4_2400();
    DramConfig c = DramConfig::from(no_refresh(t));
    DramModel m(c);
    m.access(addr_of(c, 1, 0, 0), false, 0);  // open bank 0 (group 0)
    m.access(addr_of(c, 1, 1, 0), false, 0);  // open bank 1 (group 1)
    const int64_t T = 1'000'000, B = t.burst_ps();
    DramAccessInfo w, r;
    m.access(addr_of(c, 1, 0, 1), true, T, &w);
    EXPECT_EQ(int64_t(w.col_ps), T);
    EXPECT_EQ(int64_t(w.done_ps), T + t.tCWL + B);
    // Same bank group: read command tWTR_L after the end of the write data.
    m.access(addr_of(c, 1, 0, 2), false, T, &r);
    EXPECT_EQ(int64_t(r.col_ps), T + t.tCWL + B + t.tWTR_L);
    // Another write/read pair, other bank group: tWTR_S.
    const int64_t T2 = 2'000'000;
    m.access(addr_of(c, 1, 0, 3), true, T2, &w);
    m.access(addr_of(c, 1, 1, 3), false, T2, &r);
    EXPECT_EQ(int64_t(r.col_ps), T2 + t.tCWL + B + t.tWTR_S);
    // Read then write: write data starts tRTW after the read data ends.
    const int64_t T3 = 3'000'000;
    m.access(addr_of(c, 1, 1, 4), false, T3, &r);
    m.access(addr_of(c, 1, 0, 4), true, T3, &w);
    EXPECT_EQ(int64_t(w.data_start_ps), T3 + t.tCL + B + t.tRTW);
    // Without the write, the read is a plain row hit.
    m.access(addr_of(c, 1, 0, 5), false, 4'000'000, &r);
    EXPECT_EQ(int64_t(r.done_ps) - 4'000'000, t.hit_ps());
}

TEST(DramModel, OutOfOrderArrivalUsesEarlierFreeSlots) {
    DramTiming t = no_refresh(DramTiming::DDR4_2400());
    DramConfig c = DramConfig::from(t);
    DramModel m(c);
    DramAccessInfo a, b, d;
    m.access(addr_of(c, 1, 0, 0), false, 1'000'000, &a);  // booked first, arrives at 1 us
    // Booked later but arriving earlier: served at once, not after A.
    EXPECT_EQ(m.access(addr_of(c, 1, 1, 0), false, 0, &b), uint64_t(t.closed_ps()));
    // Same for a write and for a row hit slotted before A's data.
    EXPECT_EQ(m.access(addr_of(c, 1, 1, 1), true, 100'000) - 100'000, uint64_t(t.tCWL + t.burst_ps()));
    EXPECT_EQ(m.access(addr_of(c, 1, 1, 2), false, 900'000) - 900'000, uint64_t(t.hit_ps()));
    // A request whose data would collide with A's goes right after it.
    m.access(addr_of(c, 1, 2, 0), false, 1'000'001, &d);
    EXPECT_GE(d.data_start_ps, a.done_ps);
    EXPECT_EQ(d.data_start_ps, a.done_ps);  // tRRD_S == burst here: back to back
    // Row state is kept in call order: a hit to A's row arriving before A
    // still waits for A's activate.
    DramAccessInfo h;
    m.access(addr_of(c, 1, 0, 9), false, 0, &h);
    EXPECT_EQ(h.result, DramRowResult::Hit);
    EXPECT_GE(int64_t(h.col_ps), int64_t(a.act_ps) + t.tRCD);
}

TEST(DramModel, ClosedPagePolicy) {
    DramTiming t = no_refresh(DramTiming::DDR4_2400());
    DramConfig c = DramConfig::from(t);
    c.policy = DramPagePolicy::Closed;
    DramModel m(c);
    const int64_t tck = 833;
    DramAccessInfo i;
    EXPECT_EQ(m.access(addr_of(c, 1, 0, 0), false, 0, &i), uint64_t(t.closed_ps()));
    // Same row again: auto-precharge at max(tRAS, tRCD + tRTP) = 39 tCK, ACT tRP later.
    EXPECT_EQ(m.access(addr_of(c, 1, 0, 1), false, 0, &i), uint64_t(55 * tck + t.closed_ps()));
    EXPECT_EQ(int64_t(i.act_ps), 55 * tck);
    EXPECT_EQ(i.result, DramRowResult::Closed);
    // Out of order: a bank-0 request arriving at 10 us is booked, then one at
    // 200 ns still finds the bank free.
    m.access(addr_of(c, 1, 0, 2), false, 10'000'000);
    EXPECT_EQ(m.access(addr_of(c, 1, 0, 3), false, 200'000), uint64_t(200'000 + t.closed_ps()));
    EXPECT_EQ(m.stats().row_misses, 4u);
    EXPECT_EQ(m.stats().row_hits, 0u);
}

// Random traffic booked in shuffled time order against independent checks of
// every constraint the model claims to enforce.
TEST(DramModel, RandomOutOfOrderTrafficKeepsEveryConstraint) {
    for (DramTiming t : {DramTiming::DDR4_2400(), DramTiming::HBM2()}) {
        SCOPED_TRACE(t.name);
        t.tREFI = 1'000'000;  // frequent refresh to exercise it
        t.tRFC = 100'000;
        DramConfig c = DramConfig::from(t, 2);
        DramModel m(c);
        std::mt19937_64 rng(42);
        struct Req { uint64_t arrival; uint64_t addr; bool write; DramAccessInfo info; };
        std::vector<Req> reqs(6000);
        for (size_t k = 0; k < reqs.size(); ++k) {
            reqs[k].arrival = rng() % 20'000'000;
            uint64_t row = rng() % 4, bank = rng() % t.banks, col = rng() % 16, ch = rng() % 2;
            reqs[k].addr = addr_of(c, row, uint32_t(bank), uint32_t(col), uint32_t(ch));
            reqs[k].write = rng() % 3 == 0;
        }
        for (Req& r : reqs) m.access(r.addr, r.write, r.arrival, &r.info);

        const int64_t D = t.data_ps(64);
        for (uint32_t ch = 0; ch < 2; ++ch) {
            std::vector<const DramAccessInfo*> v;
            std::vector<std::pair<int64_t, uint32_t>> acts;
            for (const Req& r : reqs)
                if (r.info.addr.channel == ch) {
                    v.push_back(&r.info);
                    if (r.info.act_ps != DramAccessInfo::kNone) acts.push_back({int64_t(r.info.act_ps), r.info.addr.bank_group});
                }
            std::sort(v.begin(), v.end(), [](auto* x, auto* y) { return x->col_ps < y->col_ps; });
            for (size_t i = 0; i < v.size(); ++i)
                for (size_t j = i + 1; j < v.size() && v[j]->col_ps < v[i]->col_ps + 200'000; ++j) {
                    const DramAccessInfo &a = *v[i], &b = *v[j];
                    bool same = a.addr.bank_group == b.addr.bank_group;
                    int64_t ccd = same ? t.tCCD_L : t.tCCD_S, wtr = same ? t.tWTR_L : t.tWTR_S;
                    int64_t ac = int64_t(a.col_ps), bc = int64_t(b.col_ps);
                    int64_t a0 = int64_t(a.data_start_ps), a1 = int64_t(a.done_ps);
                    int64_t b0 = int64_t(b.data_start_ps), b1 = int64_t(b.done_ps);
                    ASSERT_GE(bc - ac, ccd);
                    if (a.write == b.write) ASSERT_TRUE(b0 >= a1 || b1 <= a0);
                    else if (a.write) ASSERT_TRUE(bc >= a1 + wtr || b1 + t.tRTW <= a0);
                    else ASSERT_TRUE(b0 >= a1 + t.tRTW || b1 + wtr <= ac);
                }
            std::sort(acts.begin(), acts.end());
            for (size_t i = 0; i < acts.size(); ++i) {
                for (size_t j = i + 1; j < acts.size() && acts[j].first < acts[i].first + t.tRRD_L; ++j)
                    ASSERT_GE(acts[j].first - acts[i].first,
                              acts[i].second == acts[j].second ? t.tRRD_L : t.tRRD_S);
                if (i + 4 < acts.size()) {
                    ASSERT_GE(acts[i + 4].first - acts[i].first, t.tFAW);
                }
            }
            int64_t off = int64_t(m.refresh_offset_ps(ch));
            auto in_refresh = [&](int64_t x) {
                int64_t k = (x - off + t.tRP) / t.tREFI;
                return k >= 1 && x >= off + k * t.tREFI - t.tRP && x < off + k * t.tREFI + t.tRFC;
            };
            for (const DramAccessInfo* i : v) {
                ASSERT_FALSE(in_refresh(int64_t(i->col_ps)));
                if (i->act_ps != DramAccessInfo::kNone) {
                    ASSERT_FALSE(in_refresh(int64_t(i->act_ps)));
                    ASSERT_GE(int64_t(i->col_ps), int64_t(i->act_ps) + t.tRCD);
                }
                if (i->pre_ps != DramAccessInfo::kNone) {
                    ASSERT_EQ(i->act_ps - i->pre_ps, uint64_t(t.tRP));
                }
                ASSERT_GE(i->col_ps, i->arrival_ps);
                ASSERT_EQ(int64_t(i->done_ps - i->data_start_ps), D);
            }
        }
        DramStats s = m.stats();
        EXPECT_EQ(s.reads + s.writes, reqs.size());
        EXPECT_EQ(s.row_hits + s.row_misses + s.row_conflicts, reqs.size());
        EXPECT_GT(s.refreshes, 0u);
        uint64_t busy = 0;
        for (uint64_t b : s.bank_busy_ps) busy += b;
        EXPECT_GT(busy, 0u);
    }
}
