// Block testbench of the approximately-timed depth pipeline (tlm/at_job.h,
// tlm/at_cache.h, tlm/at_pipeline.h, tlm/at_bus.h):
//   TileDriver (initiator on tiles_in) -> AtDepthStage -> AtCache x3 -> AtMemoryBus
// with pass-through taps on the depth cache's port and on its bus link that
// log every phase with its time. Jobs are built by hand (no functional core)
// and every expected time is worked out below from the parameters:
//   clock 1000 MHz: 1 cycle = 1 ns (one port slot a cycle, one tile issue a cycle)
//   cache hit_cycles = 2: hit = 2 ns after the port slot
//   bus slot = 2 ns (64 B at 32 B/cycle), read latency 100 ns, writes posted
//   a clean read miss granted at once: slot 2 + latency 100 + hit 2 = 104 ns
// The driver sends its first tile at t0 = 10 ns; the stage issues it a delta
// later at the same instant.
#include <gtest/gtest.h>

#include <deque>
#include <map>
#include <memory>
#include <vector>

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "testbench/blocks/tb_util.h"
#include "tlm/at_bus.h"
#include "tlm/at_cache.h"
#include "tlm/at_pipeline.h"
#include "tlm/memory_map.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

constexpr double kClockMhz = 1000.0;
constexpr uint32_t kHitCycles = 2, kTxnBytes = 64, kFrames = 16;
const sc_time kHit = ns(2), kSlot = ns(2), kLat = ns(100), t0 = ns(10);
const sc_time kMiss = kSlot + kLat + kHit;  // 104 ns

TileGeometry geometry() {
    TileGeometry g;
    g.width = g.height = 64;  // 8 x 8 tiles of 8 x 8 pixels, 4 spp: 64 tiles of 1024 B
    return g;
}

// ---- job building (what AtRecorder would record)
uint32_t op_hit(AtJob& j, bool write, uint32_t slot) {
    AtItem it;
    it.kind = AtItem::Op;
    it.cache = AtCacheId::Depth;
    it.write = write;
    it.hit = true;
    it.slot = slot;
    it.txn_begin = it.txn_end = uint32_t(j.txns.size());
    j.items.push_back(it);
    return uint32_t(j.items.size() - 1);
}
uint32_t op_miss(AtJob& j, uint32_t slot, std::vector<AtBusTxn> txns) {
    const uint32_t i = op_hit(j, false, slot);
    j.items[i].hit = false;
    for (const AtBusTxn& t : txns) j.txns.push_back(t);
    j.items[i].txn_end = uint32_t(j.txns.size());
    return i;
}
uint32_t barrier(AtJob& j, AtResource r, sc_time latency, sc_time occupancy) {
    AtItem it;
    it.kind = AtItem::Barrier;
    it.resource = r;
    it.latency = latency;
    it.occupancy = occupancy;
    j.items.push_back(it);
    return uint32_t(j.items.size() - 1);
}

// ---- a pass-through that logs every phase crossing it (time = now + annotated delay)
struct Tap : sc_module {
    struct Ev { sc_time t; tlm::tlm_phase ph; const AtItem* item; uint64_t addr; bool write; };
    tlm_utils::simple_target_socket<Tap> in;
    tlm_utils::simple_initiator_socket<Tap> out;
    std::vector<Ev> log;
    explicit Tap(sc_module_name n) : sc_module(n), in("in"), out("out") {
        in.register_nb_transport_fw(this, &Tap::fw);
        out.register_nb_transport_bw(this, &Tap::bw);
    }
    void note(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph, const sc_time& d) {
        const AtOpExtension* e = gp.get_extension<AtOpExtension>();
        log.push_back({sc_time_stamp() + d, ph, e ? e->item : nullptr, gp.get_address(), gp.is_write()});
    }
    tlm::tlm_sync_enum fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
        note(gp, ph, d);
        tlm::tlm_sync_enum s = out->nb_transport_fw(gp, ph, d);
        if (s != tlm::TLM_ACCEPTED) note(gp, ph, d);  // the phase the target answered with
        return s;
    }
    tlm::tlm_sync_enum bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
        note(gp, ph, d);
        return in->nb_transport_bw(gp, ph, d);
    }
    // The first time `ph` crossed for a cache op (by its item) / a bus transaction.
    sc_time at(const AtItem& item, tlm::tlm_phase ph) const {
        for (const Ev& e : log)
            if (e.item == &item && e.ph == ph) return e.t;
        ADD_FAILURE() << "no " << ph << " for the op";
        return SC_ZERO_TIME;
    }
    sc_time at(uint64_t addr, bool write, tlm::tlm_phase ph) const {
        for (const Ev& e : log)
            if (!e.item && e.addr == addr && e.write == write && e.ph == ph) return e.t;
        ADD_FAILURE() << "no " << ph << " for bus txn " << addr;
        return SC_ZERO_TIME;
    }
};

// ---- driver of tiles_in: sends tile after tile (the next only after END_REQ)
struct TileDriver : sc_module {
    struct Tile {
        AtJob job;
        sc_time send_at, end_req, issue, done;
        bool got_end_req = false, done_ok = false;
        tlm::tlm_generic_payload gp;
    };
    tlm_utils::simple_initiator_socket<TileDriver> socket;
    std::deque<Tile> tiles;  // stable addresses: the stage points at the jobs
    std::map<tlm::tlm_generic_payload*, Tile*> by_gp;
    sc_event end_req_ev;
    sc_time last_issue;  // set by AtDepthStage::on_tile_done just before its BEGIN_RESP
    bool annotate = false;  // send every tile at once, timed by the BEGIN_REQ delay instead of waiting

    SC_HAS_PROCESS(TileDriver);
    explicit TileDriver(sc_module_name n) : sc_module(n), socket("socket") {
        socket.register_nb_transport_bw(this, &TileDriver::bw);
        SC_THREAD(run);
    }
    AtJob& add(uint32_t tile, sc_time send_at) {
        tiles.emplace_back();
        tiles.back().job.tile = tile;
        tiles.back().send_at = send_at;
        return tiles.back().job;
    }
    void run() {
        for (Tile& t : tiles) {
            if (!annotate && t.send_at > sc_time_stamp()) wait(t.send_at - sc_time_stamp());
            auto* e = new AtOpExtension;
            e->job = &t.job;
            t.gp.set_extension(e);
            by_gp[&t.gp] = &t;
            tlm::tlm_phase ph = tlm::BEGIN_REQ;
            sc_time d = t.send_at > sc_time_stamp() ? t.send_at - sc_time_stamp() : SC_ZERO_TIME;
            tlm::tlm_sync_enum s = socket->nb_transport_fw(t.gp, ph, d);
            if (s == tlm::TLM_UPDATED) {
                EXPECT_EQ(ph, tlm::END_REQ);
                t.end_req = sc_time_stamp() + d;
                t.got_end_req = true;
            } else {
                EXPECT_EQ(s, tlm::TLM_ACCEPTED);
            }
            while (!t.got_end_req) wait(end_req_ev);  // base protocol: next BEGIN_REQ after END_REQ
        }
    }
    tlm::tlm_sync_enum bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
        Tile* t = by_gp.at(&gp);
        if (ph == tlm::END_REQ) {
            t->end_req = sc_time_stamp() + d;
            t->got_end_req = true;
            end_req_ev.notify(d);
            return tlm::TLM_ACCEPTED;
        }
        EXPECT_EQ(ph, tlm::BEGIN_RESP);
        t->done = sc_time_stamp() + d;
        t->issue = last_issue;
        t->done_ok = true;
        return tlm::TLM_COMPLETED;
    }
};

// driver -> depth stage -> {depth (tapped), tile-table, HiZ} caches -> bus (depth link tapped)
struct Bench : sc_module {
    MemoryMap map{geometry()};
    AtUnits units;
    AtMemoryBus bus;
    std::unique_ptr<AtCache> cache[kAtCaches];
    Tap port_tap{"port_tap"}, bus_tap{"bus_tap"};
    AtDepthStage stage;
    TileDriver drv{"drv"};
    Bench(sc_module_name n, uint32_t fifo_depth, uint32_t tiles_in_flight)
        : sc_module(n), bus("bus", map, kSlot, kLat, nullptr),
          stage("stage", fifo_depth, tiles_in_flight, uint32_t(map.tile_count), kClockMhz, units) {
        const char* names[kAtCaches] = {"depth_cache", "tile_table_cache", "hiz_cache"};
        for (int i = 0; i < kAtCaches; ++i)
            cache[i] = std::make_unique<AtCache>(names[i], kFrames, kHitCycles, kClockMhz, kTxnBytes);
        stage.to_cache[0].bind(port_tap.in);
        port_tap.out.bind(cache[0]->target);
        cache[0]->to_bus.bind(bus_tap.in);
        bus_tap.out.bind(bus.clients);
        for (int i = 1; i < kAtCaches; ++i) {
            stage.to_cache[i].bind(cache[i]->target);
            cache[i]->to_bus.bind(bus.clients);
        }
        drv.socket.bind(stage.tiles_in);
        stage.on_tile_done = [this](const sc_time& issue, const sc_time&) { drv.last_issue = issue; };
    }
    uint64_t line(uint32_t tile, uint32_t l) const { return map.tile_addr(tile) + 64u * l; }
    const TileDriver::Tile& tile(size_t i) const { return drv.tiles[i]; }
    AtCache& depth() { return *cache[0]; }
    nlohmann::json stats() const {
        nlohmann::json st;
        stage.report(st);
        return st;
    }
};

void expect_all_done(const Bench& b) {
    for (size_t i = 0; i < b.drv.tiles.size(); ++i) EXPECT_TRUE(b.tile(i).done_ok) << "tile " << i << " never finished";
    EXPECT_TRUE(b.stage.idle());
}

}  // namespace

// 1. [hit read, Barrier(Compute, latency 3, occupancy 3), hit write] on tile 0:
//   t0 = 10   issue; the read takes the port slot at 10 (END_REQ at once)
//   12        read BEGIN_RESP (10 + hit 2); the barrier books Compute 12..15
//   15        barrier over (12 + latency 3): the write takes the port at 15
//   17        write BEGIN_RESP (15 + 2): the tile is done -> BEGIN_RESP to the driver
TEST(AtPipelineTb, SingleHitComputeWrite) {
    auto* b = new Bench("b", 4, 2);
    AtJob& j = b->drv.add(0, t0);
    const uint32_t rd = op_hit(j, false, 0);
    barrier(j, AtResource::Compute, ns(3), ns(3));
    const uint32_t wr = op_hit(j, true, 0);
    sc_start();
    expect_all_done(*b);
    const auto& t = b->tile(0);
    EXPECT_EQ(t.end_req, t0) << "FIFO had room: END_REQ at once";
    EXPECT_EQ(t.issue, t0);
    EXPECT_EQ(b->port_tap.at(j.items[rd], tlm::BEGIN_REQ), t0);
    EXPECT_EQ(b->port_tap.at(j.items[rd], tlm::END_REQ), t0) << "port slot at t0";
    EXPECT_EQ(b->port_tap.at(j.items[rd], tlm::BEGIN_RESP), t0 + kHit);
    EXPECT_EQ(b->port_tap.at(j.items[wr], tlm::BEGIN_REQ), t0 + kHit + ns(3));
    EXPECT_EQ(b->port_tap.at(j.items[wr], tlm::BEGIN_RESP), t0 + kHit + ns(3) + kHit);
    EXPECT_EQ(t.done, ns(17));
    EXPECT_EQ(b->units.free_at[int(AtResource::Compute)], ns(15));
    EXPECT_EQ(b->units.busy[int(AtResource::Compute)], ns(3));
    EXPECT_EQ(b->depth().accesses(), 2u);
    EXPECT_EQ(b->depth().misses(), 0u);
    EXPECT_EQ(b->depth().port_wait(), SC_ZERO_TIME);
    EXPECT_TRUE(b->bus_tap.log.empty()) << "hits never reach the bus";
}

// 2. A read miss on slot 3 with a dirty victim, txns [write victim V, read fill F]:
//   10        port slot; both txns queued to the bus; the write is granted at 10
//   12        write slot ends: posted BEGIN_RESP at 12; the read is granted at 12
//   114       read BEGIN_RESP (12 + slot 2 + latency 100) = t0 + 2 + 2 + 100
//   116       the access's BEGIN_RESP (114 + hit 2): the tile is done
TEST(AtPipelineTb, MissWithDirtyVictim) {
    auto* b = new Bench("b", 4, 2);
    const uint64_t victim = b->line(9, 0), fill = b->line(1, 0);
    ASSERT_EQ(b->map.stream_of(victim), Stream::Depth);
    AtJob& j = b->drv.add(1, t0);
    const uint32_t m = op_miss(j, 3, {{victim, true}, {fill, false}});
    sc_start();
    expect_all_done(*b);
    const Tap& bt = b->bus_tap;
    EXPECT_EQ(bt.at(victim, true, tlm::BEGIN_REQ), t0);
    EXPECT_EQ(bt.at(victim, true, tlm::END_REQ), t0) << "write granted at once";
    EXPECT_EQ(bt.at(victim, true, tlm::BEGIN_RESP), t0 + kSlot) << "posted: no latency";
    EXPECT_EQ(bt.at(fill, false, tlm::BEGIN_REQ), t0) << "sent on the write's END_REQ";
    EXPECT_EQ(bt.at(fill, false, tlm::END_REQ), t0 + kSlot) << "a slot later";
    EXPECT_EQ(bt.at(fill, false, tlm::BEGIN_RESP), ns(10 + 2 + 2 + 100));
    EXPECT_EQ(b->port_tap.at(j.items[m], tlm::BEGIN_RESP), ns(114) + kHit);
    EXPECT_EQ(b->tile(0).done, ns(116));
    EXPECT_EQ(b->depth().misses(), 1u);
    EXPECT_EQ(b->depth().fill_time(), ns(104)) << "miss start 10 -> fill done 114";
    EXPECT_EQ(b->bus.granted(), 2u);
    EXPECT_TRUE(b->depth().idle());
}

// 3. Two parallel read hits (slots 0, 1) in one job: both BEGIN_REQs leave at 10;
//   op A gets the port slot at 10 -> BEGIN_RESP 12
//   op B gets it one cycle later, 11 (END_REQ annotated +1 ns) -> BEGIN_RESP 13
//   the job waits for both: done at 13
TEST(AtPipelineTb, ParallelHitsSerialiseAtThePort) {
    auto* b = new Bench("b", 4, 2);
    AtJob& j = b->drv.add(0, t0);
    const uint32_t a = op_hit(j, false, 0), c = op_hit(j, false, 1);
    sc_start();
    expect_all_done(*b);
    const Tap& pt = b->port_tap;
    EXPECT_EQ(pt.at(j.items[a], tlm::BEGIN_REQ), t0);
    EXPECT_EQ(pt.at(j.items[c], tlm::BEGIN_REQ), t0) << "consecutive ops run in parallel";
    EXPECT_EQ(pt.at(j.items[a], tlm::END_REQ), t0);
    EXPECT_EQ(pt.at(j.items[c], tlm::END_REQ), t0 + ns(1)) << "one access a cycle";
    EXPECT_EQ(pt.at(j.items[a], tlm::BEGIN_RESP), ns(12));
    EXPECT_EQ(pt.at(j.items[c], tlm::BEGIN_RESP), ns(13));
    EXPECT_EQ(b->tile(0).done, ns(13));
    EXPECT_EQ(b->depth().port_wait(), ns(1));
}

// 4. MSHR merge. Job A (tile 0, t0): read miss on slot 5 (fill F only):
//   port 10, bus grant 10, fill BEGIN_RESP 112 (10 + 2 + 100), A's response 114.
// Job B (tile 1, sent at 50, while the fill is in flight): read hit on slot 5:
//   port slot 50, but the frame is filling -> waits: max(50, 112) + hit 2 = 114
//   (an unmerged hit would answer at 52).
// Job C (tile 2, sent at 200, after the fill): hit on slot 5, ready since 112:
//   200 + 2 = 202, not a merge. fill_merges() == 1.
TEST(AtPipelineTb, HitOnAFillingFrameMerges) {
    auto* b = new Bench("b", 4, 2);
    AtJob& ja = b->drv.add(0, t0);
    const uint32_t m = op_miss(ja, 5, {{b->line(0, 0), false}});
    AtJob& jb = b->drv.add(1, ns(50));
    const uint32_t h = op_hit(jb, false, 5);
    AtJob& jc = b->drv.add(2, ns(200));
    op_hit(jc, false, 5);
    sc_start();
    expect_all_done(*b);
    EXPECT_EQ(b->port_tap.at(ja.items[m], tlm::BEGIN_RESP), ns(114));
    EXPECT_EQ(b->port_tap.at(jb.items[h], tlm::END_REQ), ns(50)) << "the port itself was free";
    EXPECT_EQ(b->tile(1).issue, ns(50));
    EXPECT_EQ(b->tile(1).done, ns(112) + kHit) << "fill done + hit";
    EXPECT_EQ(b->tile(0).done, ns(114));
    EXPECT_EQ(b->tile(2).done, ns(202));
    EXPECT_EQ(b->depth().fill_merges(), 1u);
    EXPECT_EQ(b->depth().misses(), 1u);
}

// 5. Scoreboard (tiles_in_flight 3, so the in-order window of 3 is not what holds B):
//   A tile 7, read miss: issue 10, done 10 + 104 = 114
//   C tile 8, read hit:  issue 11 (one a cycle), done 13 -- overlaps A
//   B tile 7, read hit:  waits at the head of the FIFO for A (same tile):
//                        issue 114 (A's done), done 116
TEST(AtPipelineTb, ScoreboardHoldsTheSameTile) {
    auto* b = new Bench("b", 4, 3);
    op_miss(b->drv.add(7, t0), 1, {{b->line(7, 0), false}});
    op_hit(b->drv.add(8, t0), false, 3);
    op_hit(b->drv.add(7, t0), false, 2);
    sc_start();
    expect_all_done(*b);
    const auto &a = b->tile(0), &c = b->tile(1), &bb = b->tile(2);
    EXPECT_EQ(a.issue, t0);
    EXPECT_EQ(a.done, t0 + kMiss);
    EXPECT_EQ(c.issue, t0 + ns(1));
    EXPECT_EQ(c.done, ns(13));
    EXPECT_LT(c.issue, a.done) << "a different tile overlaps";
    EXPECT_EQ(bb.issue, a.done) << "the same tile issues only after the previous one is done";
    EXPECT_EQ(bb.done, ns(116));
    EXPECT_EQ(b->stats()["at.depth.interlock_waits"], 1);
}

// 6. Two independent read misses (A tile 0 slot 0, B tile 1 slot 1), both at t0, in two
// benches that differ only in tiles_in_flight:
//   1 in flight: A issue 10, done 114; B issues at A's done, 114: bus grant 114,
//                fill 116 + 100 = 216, done 218 = A's done + one miss (104)
//   2 in flight: A as above; B issues at 11, port 11, its fill waits for A's
//                bus slot (10..12): grant 12, fill 114, done 116 = A's done + one slot
TEST(AtPipelineTb, TilesInFlightOneVsTwo) {
    auto* one = new Bench("one", 4, 1);
    auto* two = new Bench("two", 4, 2);
    for (Bench* b : {one, two}) {
        op_miss(b->drv.add(0, t0), 0, {{b->line(0, 0), false}});
        op_miss(b->drv.add(1, t0), 1, {{b->line(1, 0), false}});
    }
    sc_start();
    expect_all_done(*one);
    expect_all_done(*two);
    EXPECT_EQ(one->tile(0).done, ns(114));
    EXPECT_EQ(one->tile(1).issue, ns(114));
    EXPECT_EQ(one->tile(1).done, ns(114) + kMiss) << "serialised";
    EXPECT_EQ(one->bus_tap.at(one->line(1, 0), false, tlm::END_REQ), ns(114));
    EXPECT_EQ(two->tile(0).done, ns(114));
    EXPECT_EQ(two->tile(1).issue, ns(11));
    EXPECT_EQ(two->bus_tap.at(two->line(1, 0), false, tlm::BEGIN_REQ), ns(11));
    EXPECT_EQ(two->bus_tap.at(two->line(1, 0), false, tlm::END_REQ), ns(12)) << "after A's slot";
    EXPECT_EQ(two->tile(1).done, ns(114) + kSlot) << "overlapped";
}

// 7. FIFO back-pressure: fifo_depth 1, tiles_in_flight 1; three jobs (tiles 0, 1, 2),
// each [hit read, Barrier(None, latency 20)] = 2 + 20 = 22 ns from issue. The driver
// sends each as soon as the previous has its END_REQ, starting at 10:
//   A at 10: FIFO empty -> END_REQ 10
//   B at 10: FIFO holds A (issued a delta later) -> parked; END_REQ when A issues, 10
//   C at 10: FIFO holds B, A in flight (1 context) -> parked
//   A done 32 -> B issues 32 and C enters the FIFO: C's END_REQ at 32
//   B done 54, C issues 54, done 76
TEST(AtPipelineTb, FifoBackPressure) {
    auto* b = new Bench("b", 1, 1);
    for (uint32_t k = 0; k < 3; ++k) {
        AtJob& j = b->drv.add(k, t0);
        op_hit(j, false, k);
        barrier(j, AtResource::None, ns(20), SC_ZERO_TIME);
    }
    sc_start();
    expect_all_done(*b);
    const auto &a = b->tile(0), &bb = b->tile(1), &c = b->tile(2);
    EXPECT_EQ(a.end_req, t0);
    EXPECT_EQ(bb.end_req, t0) << "when A left the FIFO";
    EXPECT_EQ(a.issue, t0);
    EXPECT_EQ(a.done, ns(32));
    EXPECT_EQ(bb.issue, ns(32));
    EXPECT_EQ(c.end_req, bb.issue) << "the third END_REQ only when a tile issues";
    EXPECT_EQ(bb.done, ns(54));
    EXPECT_EQ(c.issue, ns(54));
    EXPECT_EQ(c.done, ns(76));
    EXPECT_EQ(b->stats()["at.depth.fifo_full"], 2);
}

// 8. Compute barriers in issue order (tiles_in_flight 2):
//   A (older, tile 0): [miss read slot 0, Compute(3, 3), hit write slot 0]
//     issue 10, fill 112, response 114, Compute 114..117, write at 117, done 119
//   B (younger, tile 1): [hit read slot 1, Compute(3, 3), hit write slot 1]
//     issue 11, read done 13, but its Compute waits for A's turn: booked at 114
//     behind A's occupancy -> starts 117, write at 120, done 122
//     (out of order it would have computed at 13 and been done at 18)
TEST(AtPipelineTb, ComputeInIssueOrder) {
    auto* b = new Bench("b", 4, 2);
    AtJob& ja = b->drv.add(0, t0);
    op_miss(ja, 0, {{b->line(0, 0), false}});
    barrier(ja, AtResource::Compute, ns(3), ns(3));
    const uint32_t wa = op_hit(ja, true, 0);
    AtJob& jb = b->drv.add(1, t0);
    const uint32_t rb = op_hit(jb, false, 1);
    barrier(jb, AtResource::Compute, ns(3), ns(3));
    const uint32_t wb = op_hit(jb, true, 1);
    sc_start();
    expect_all_done(*b);
    EXPECT_EQ(b->port_tap.at(jb.items[rb], tlm::BEGIN_RESP), ns(13)) << "B's data is in early";
    EXPECT_EQ(b->port_tap.at(ja.items[wa], tlm::BEGIN_REQ), ns(117));
    EXPECT_EQ(b->port_tap.at(jb.items[wb], tlm::BEGIN_REQ), ns(120)) << "B computed 117..120, after A";
    EXPECT_GE(b->port_tap.at(jb.items[wb], tlm::BEGIN_REQ), b->port_tap.at(ja.items[wa], tlm::BEGIN_REQ));
    EXPECT_EQ(b->tile(0).done, ns(119));
    EXPECT_EQ(b->tile(1).done, ns(122));
    EXPECT_EQ(b->units.free_at[int(AtResource::Compute)], ns(120));
    EXPECT_EQ(b->units.busy[int(AtResource::Compute)], ns(6));
}

// 8b. A job without a Compute barrier passes its turn when it ends: A (older,
// a miss, no compute) done at 10 + 104 = 114; B (younger: hit 10..12, compute)
// may compute only when A has ended: 114..117, then its write 117 -> 119.
// (Before the fix B waited for A's compute forever and never finished.)
TEST(AtPipelineTb, JobWithoutComputePassesItsTurn) {
    auto* b = new Bench("b", 4, 2);
    AtJob& ja = b->drv.add(0, t0);
    op_miss(ja, 0, {{b->line(0, 0), false}});
    AtJob& jb = b->drv.add(1, t0);
    op_hit(jb, false, 1);
    barrier(jb, AtResource::Compute, ns(3), ns(3));
    const uint32_t wb = op_hit(jb, true, 1);
    sc_start();
    expect_all_done(*b);
    EXPECT_EQ(b->tile(0).done, ns(114));
    EXPECT_EQ(b->port_tap.at(jb.items[wb], tlm::BEGIN_REQ), ns(117));
    EXPECT_EQ(b->tile(1).done, ns(119));
}

// 9. BEGIN_REQ's timing annotation. Base protocol (IEEE 1666 TLM-2.0): a BEGIN_REQ
// sent at time 0 with delay 10 ns arrives at 10 ns. A one-hit job so sent must issue
// at 10, take the port at 10 and be done at 10 + hit 2 = 12 -- as a driver that waits
// until 10 and sends with zero delay sees (test 1). (This test found that the depth
// stage ignored the annotation: the tile issued at 0 and was done at 2; annotated
// tiles now go through its PEQ. AtHizStage, the pipeline's initiator, sends zero.)
TEST(AtPipelineTb, BeginReqDelayIsHonoured) {
    auto* b = new Bench("b", 4, 2);
    b->drv.annotate = true;
    op_hit(b->drv.add(0, t0), false, 0);
    sc_start();
    expect_all_done(*b);
    EXPECT_GE(b->tile(0).end_req, t0);
    EXPECT_EQ(b->tile(0).issue, t0) << "issued before it arrived";
    EXPECT_EQ(b->tile(0).done, t0 + kHit);
}
