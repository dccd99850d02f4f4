// Block testbench of MemoryBus (tlm/memory.h): driver initiators bound to the
// multi-passthrough target -> MemoryBus -> Memory; checks computed by hand.
//   per-stream byte counts by address region (MemoryMap) and transaction count
//   malformed transactions (length, alignment) are rejected and not counted
//   bandwidth: N back-to-back 64 B transactions take N * ceil(64 / bytes_per_cycle)
//     cycles of bus; completion of the i-th read = arrival + (i+1) * slot + latency
//   posted writes return at arrival + slot and take their slots in arrival
//     order: before a read that arrives at or after them, never ahead of a
//     read that arrived first; finish() places the rest
//   order-independent booking: a request with an EARLIER time than one already
//     booked takes the free gap before it, and only a gap that is long enough
//   smaller transactions (16 / 32 B): slot = ceil(transaction / bytes_per_cycle),
//     only transactions of exactly that size are accepted
//   functional mode (timed = false) returns zero delay
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/memory.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

// 32x32 pixels, 8x8 tiles, 1 spp: 16 tiles of 256 B.
//   depth [0, 4096), HiZ [4096, 8192) (128 B used), tile table [8192, 12288)
MemoryMap small_map() {
    TileGeometry g;
    g.width = 32;
    g.height = 32;
    g.tile_w = 8;
    g.tile_h = 8;
    g.spp = 1;
    return MemoryMap(g);
}

struct BusBench : sc_module {
    MemoryMap map;
    MemPort a{"a"}, c{"c"};
    MemoryBus bus;
    Memory mem;
    std::function<void(BusBench&)> body;
    bool finished = false;

    SC_HAS_PROCESS(BusBench);
    BusBench(sc_module_name n, uint32_t bytes_per_cycle, double clock_mhz, bool timed, sc_time latency,
             std::function<void(BusBench&)> b, uint32_t transaction_bytes = 64)
        : sc_module(n), map(small_map()), bus("bus", map, transaction_bytes, bytes_per_cycle, clock_mhz, timed),
          mem("mem", map.end, latency), body(std::move(b)) {
        a.socket.bind(bus.clients);
        c.socket.bind(bus.clients);
        bus.to_memory.bind(mem.target);
        SC_THREAD(run);
    }
    void run() {
        body(*this);
        finished = true;
    }
};

}  // namespace

TEST(MemoryBusTb, CountsBytesPerStreamAndFunctionalZeroDelay) {
    MemoryMap m = small_map();
    ASSERT_EQ(m.hiz_base, 4096u);
    ASSERT_EQ(m.tile_table_base, 8192u);
    std::vector<uint8_t> back(64);
    auto b = std::make_unique<BusBench>("bus_bench", 32, 1000.0, /*timed=*/false, ns(100), [&](BusBench& s) {
        uint8_t line[64];
        for (int i = 0; i < 64; ++i) line[i] = uint8_t(i * 3 + 1);
        const sc_time t = sc_time_stamp() + ns(7);
        auto ok = [&](Access x) {
            EXPECT_EQ(x.status, tlm::TLM_OK_RESPONSE);
            EXPECT_EQ(x.done, sc_time_stamp()) << "functional mode must return zero delay";
        };
        // Depth region: 3 reads, 2 writes (incl. its last line 4032).
        ok(s.a.write(0, line, 64, t));
        ok(s.c.write(4032, line, 64, t));
        ok(s.a.read(0, back.data(), 64, t));
        EXPECT_EQ(0, std::memcmp(back.data(), line, 64));
        ok(s.a.read(64, back.data(), 64, t));
        ok(s.c.read(4032, back.data(), 64, t));
        // HiZ region: first line and the padding up to the tile table: 1 read, 2 writes.
        ok(s.a.write(4096, line, 64, t));
        ok(s.c.write(8128, line, 64, t));
        ok(s.a.read(4096, back.data(), 64, t));
        // Tile table: 2 reads, 1 write.
        ok(s.c.read(8192, back.data(), 64, t));
        ok(s.c.read(8192 + 64, back.data(), 64, t));
        ok(s.a.write(8192, line, 64, t));
        // Rejected: wrong length, misaligned. Not counted, memory untouched.
        EXPECT_EQ(s.a.read(128, back.data(), 32, t).status, tlm::TLM_BURST_ERROR_RESPONSE);
        EXPECT_EQ(s.a.write(160, line, 64, t).status, tlm::TLM_BURST_ERROR_RESPONSE);
        EXPECT_EQ(s.mem.data()[160], 0);
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    const MemoryBus& bus = b->bus;
    EXPECT_EQ(bus.bytes(Stream::Depth, false), 3u * 64);
    EXPECT_EQ(bus.bytes(Stream::Depth, true), 2u * 64);
    EXPECT_EQ(bus.bytes(Stream::Hiz, false), 1u * 64);
    EXPECT_EQ(bus.bytes(Stream::Hiz, true), 2u * 64);
    EXPECT_EQ(bus.bytes(Stream::TileTable, false), 2u * 64);
    EXPECT_EQ(bus.bytes(Stream::TileTable, true), 1u * 64);
    EXPECT_EQ(bus.total_bytes(), 11u * 64);
    EXPECT_EQ(bus.transactions(), 11u);
    EXPECT_EQ(b->mem.reads(), 6u);
    EXPECT_EQ(b->mem.writes(), 5u);
    EXPECT_EQ(bus.busy_time(), SC_ZERO_TIME);
    nlohmann::json st;
    bus.report(st);
    EXPECT_EQ(st["memory.bytes.tile_table_read"], 128);
    EXPECT_EQ(st["memory.transactions"], 11);
}

TEST(MemoryBusTb, BackToBackTransactionsOccupyCeilSlots) {
    // 24 B/cycle at 800 MHz: a 64-byte transaction needs ceil(64/24) = 3 cycles
    // of 1.25 ns = 3.75 ns of bus.
    const uint32_t bpc = 24;
    const double mhz = 800.0;
    const sc_time cycle = sc_time(1000.0 / mhz, SC_NS);
    const int slot_cycles = int(std::ceil(64.0 / bpc));
    ASSERT_EQ(slot_cycles, 3);
    const sc_time slot = cycle * slot_cycles;
    const sc_time latency = ns(50);
    const int N = 8;
    std::vector<Access> reads, writes;
    sc_time arrival;
    auto b = std::make_unique<BusBench>("bus_bench", bpc, mhz, true, latency, [&](BusBench& s) {
        wait(100, SC_NS);
        arrival = sc_time_stamp() + ns(20);
        uint8_t line[64] = {};
        for (int i = 0; i < N; ++i) reads.push_back(s.a.read(uint64_t(i) * 64, line, 64, arrival));
        for (int i = 0; i < N; ++i) writes.push_back(s.c.write(4096 + uint64_t(i) * 64, line, 64, arrival));
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    ASSERT_EQ(int(reads.size()), N);
    for (int i = 0; i < N; ++i) {
        EXPECT_EQ(reads[size_t(i)].status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(reads[size_t(i)].done, arrival + slot * double(i + 1) + latency)
            << "read " << i << " done " << str(reads[size_t(i)].done);
        // Writes are posted: accepted at arrival + one slot, no memory latency.
        EXPECT_EQ(writes[size_t(i)].done, arrival + slot)
            << "write " << i << " done " << str(writes[size_t(i)].done);
    }
    // Their slots follow the reads' (same arrival, the reads were booked first).
    EXPECT_EQ(b->bus.finish(), arrival + slot * double(2 * N));
    EXPECT_EQ(reads.back().done, arrival + slot * double(N) + latency);
    EXPECT_EQ(b->bus.busy_time(), slot * double(2 * N));
    // Waiting: transaction k waited k slots.
    EXPECT_EQ(b->bus.wait_time(), slot * double((2 * N - 1) * (2 * N) / 2));
    EXPECT_EQ(b->bus.bytes(Stream::Depth, false), uint64_t(N) * 64);
    EXPECT_EQ(b->bus.bytes(Stream::Hiz, true), uint64_t(N) * 64);
}

TEST(MemoryBusTb, WholeLineBytesPerCycleGivesOneCycleSlots) {
    // 64 and 128 B/cycle at 1 GHz: one cycle (1 ns) a transaction, never less.
    const sc_time latency = ns(10);
    std::vector<Access> r64, r128;
    sc_time arrival = ns(3);
    auto body = [&](std::vector<Access>& r) {
        return [&](BusBench& s) {
            uint8_t line[64] = {};
            for (int i = 0; i < 4; ++i) r.push_back(s.a.read(uint64_t(i) * 64, line, 64, arrival));
        };
    };
    auto b64 = std::make_unique<BusBench>("bus64", 64, 1000.0, true, latency, body(r64));
    auto b128 = std::make_unique<BusBench>("bus128", 128, 1000.0, true, latency, body(r128));
    sc_start();
    ASSERT_TRUE(b64->finished && b128->finished);
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(r64[size_t(i)].done, arrival + ns(i + 1) + latency) << i;
        EXPECT_EQ(r128[size_t(i)].done, arrival + ns(i + 1) + latency) << i;
    }
    EXPECT_EQ(b64->bus.busy_time(), ns(4));
    EXPECT_EQ(b128->bus.busy_time(), ns(4));
}

TEST(MemoryBusTb, OutOfOrderArrivalsBookEarlierFreeGaps) {
    // 32 B/cycle at 1 GHz: 2 ns slots; 10 ns read latency. Two initiators, the
    // calls are made in program order but their annotated times are not.
    const sc_time L = ns(10);
    std::vector<Access> got;
    auto b = std::make_unique<BusBench>("bus_bench", 32, 1000.0, true, L, [&](BusBench& s) {
        uint8_t line[64] = {};
        const sc_time t0 = sc_time_stamp();  // 0
        got.push_back(s.a.read(0, line, 64, t0 + ns(100)));   // books [100,102)
        got.push_back(s.c.read(64, line, 64, t0 + ns(10)));   // earlier: free at 10 -> [10,12)
        got.push_back(s.c.read(128, line, 64, t0 + ns(99)));  // [99,101) overlaps -> [102,104)
        got.push_back(s.a.write(192, line, 64, t0 + ns(95)));  // posted; placed by the next read: [95,97) free
        got.push_back(s.c.write(256, line, 64, t0 + ns(96)));  // posted; then [97,99), exactly fits
        got.push_back(s.a.read(320, line, 64, t0 + ns(97)));   // places both writes first (they arrived
                                                               // first); 99..101 too short -> [104,106)
        // Past bookings are forgotten once time moves on; a request now starts now.
        wait(500, SC_NS);
        got.push_back(s.c.read(384, line, 64, sc_time_stamp()));
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    ASSERT_EQ(got.size(), 7u);
    // Writes return arrival + slot (posted): 97 and 98.
    const sc_time expect[7] = {ns(102) + L, ns(12) + L, ns(104) + L, ns(97), ns(98), ns(106) + L,
                               ns(502) + L};
    for (size_t i = 0; i < 7; ++i) {
        EXPECT_EQ(got[i].status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(got[i].done, expect[i]) << "request " << i << " done " << str(got[i].done);
    }
    // Waits: #2 3 ns (99 -> 102), #4 1 ns (96 -> 97), #5 7 ns (97 -> 104).
    EXPECT_EQ(b->bus.wait_time(), ns(11));
    EXPECT_EQ(b->bus.busy_time(), ns(14));
    EXPECT_EQ(b->bus.transactions(), 7u);
}

// The case posted writes are placed late for: under temporal decoupling a
// block runs ahead and books write-backs arriving at 100, 102, 104, 106 ns
// (2 ns slots) before another block's read for 101 ns is booked. In a
// calendar booked in call order the read would wait for all four ([100,108),
// read [108,110), done 120); served in arrival order it waits only for the
// write that arrived before it ([100,102)): read [102,104), done 114, and the
// later writes follow: [104,106), [106,108), [108,110).
TEST(MemoryBusTb, PostedWritesDoNotHoldUpAnEarlierRead) {
    const sc_time L = ns(10);
    Access r;
    std::vector<Access> w;
    auto b = std::make_unique<BusBench>("bus_bench", 32, 1000.0, true, L, [&](BusBench& s) {
        uint8_t line[64] = {};
        for (int i = 0; i < 4; ++i) w.push_back(s.c.write(4096 + uint64_t(i) * 64, line, 64, ns(100 + 2 * i)));
        r = s.a.read(0, line, 64, ns(101));
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    EXPECT_EQ(r.done, ns(104) + L);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(w[size_t(i)].done, ns(102 + 2 * i)) << i;
    EXPECT_EQ(b->bus.finish(), ns(110)) << "writes 102, 104 and 106 go after the read";
    EXPECT_EQ(b->bus.busy_time(), ns(10));
}

TEST(MemoryBusTb, SmallTransactionsTakeCeilOfTheirOwnSize) {
    // 24 B/cycle at 1 GHz: 32-byte transactions need ceil(32/24) = 2 cycles,
    // 16-byte ones ceil(16/24) = 1.
    const sc_time latency = ns(10);
    std::vector<Access> r32, r16;
    std::vector<tlm::tlm_response_status> bad;
    auto b32 = std::make_unique<BusBench>("bus32", 24, 1000.0, true, latency, [&](BusBench& s) {
        uint8_t buf[64] = {};
        for (int i = 0; i < 4; ++i) r32.push_back(s.a.read(uint64_t(i) * 32, buf, 32, ns(5)));
        bad.push_back(s.a.read(0, buf, 64, ns(5)).status);   // a whole 64-byte line: not one transaction
        bad.push_back(s.a.read(16, buf, 32, ns(5)).status);  // misaligned
    }, 32);
    auto b16 = std::make_unique<BusBench>("bus16", 24, 1000.0, true, latency, [&](BusBench& s) {
        uint8_t buf[16] = {};
        for (int i = 0; i < 4; ++i) r16.push_back(s.c.write(4096 + uint64_t(i) * 16, buf, 16, ns(5)));
    }, 16);
    sc_start();
    ASSERT_TRUE(b32->finished && b16->finished);
    ASSERT_EQ(int(std::ceil(32.0 / 24)), 2);
    for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(r32[size_t(i)].done, ns(5) + ns(2) * double(i + 1) + latency) << i;
        EXPECT_EQ(r16[size_t(i)].done, ns(5) + ns(1)) << i << ": posted, accepted after one slot";
    }
    for (auto st : bad) EXPECT_EQ(st, tlm::TLM_BURST_ERROR_RESPONSE);
    EXPECT_EQ(b32->bus.transactions(), 4u);
    EXPECT_EQ(b32->bus.bytes(Stream::Depth, false), 4u * 32);
    EXPECT_EQ(b16->bus.bytes(Stream::Hiz, true), 4u * 16);
    EXPECT_EQ(b16->bus.finish(), ns(5) + ns(4)) << "the four write slots back to back";
    EXPECT_EQ(b32->bus.busy_time(), ns(8));
}
