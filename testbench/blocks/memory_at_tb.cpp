// Block testbench of the approximately-timed bus (tlm/at_bus.h): initiators
// that speak the four phases themselves -> AtMemoryBus. Expected times are
// worked by hand from the slot (64 ns: 64 B at 1 B/cycle, 1000 MHz) and the
// read latency (100 ns), and cross-checked against the LT MemoryBus
// (SlotCalendar) on the same request stream:
//   back-to-back requests of one initiator: END_REQ i at i*slot (the next
//     BEGIN_REQ may only follow END_REQ), read BEGIN_RESP at (i+1)*slot + latency;
//     the LT bus books the same completions
//   two initiators at the same instant: one waits a slot (back-pressure),
//     grants alternate (round robin)
//   time order beats call order: a request sent later but for an earlier time
//     is granted first -- where the LT calendar, booking in call order, puts it
//     after the earlier-booked one (the error temporal decoupling makes)
//   writes are posted (BEGIN_RESP at the slot's end) and land in memory
//   one response in flight per initiator: a held END_RESP delays the next BEGIN_RESP
//   LT -> AT bridge: b_transport at an annotated time completes at time + slot + latency
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <map>
#include <memory>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/at_bus.h"
#include "tlm/line_access.h"
#include "tlm/memory.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

const sc_time kSlot = ns(64), kLat = ns(100);

// An initiator speaking the base protocol: sends its requests in order, each
// not before its time and not before the previous END_REQ; records phases.
struct AtDriver : sc_module {
    struct Item {
        tlm::tlm_command cmd;
        uint64_t addr;
        sc_time at;           // BEGIN_REQ annotated to this absolute time
        sc_time end_req, begin_resp;
        uint8_t data[64];
        tlm::tlm_generic_payload gp;
    };
    tlm_utils::simple_initiator_socket<AtDriver> socket;
    std::deque<Item> items;
    sc_time hold_resp = SC_ZERO_TIME;  // > 0: answer BEGIN_RESP with TLM_ACCEPTED, END_RESP this much later
    sc_event end_req_ev;
    std::map<tlm::tlm_generic_payload*, Item*> by_gp;
    tlm_utils::peq_with_cb_and_phase<AtDriver> end_resp_peq;
    sc_time start_delay = SC_ZERO_TIME;

    SC_HAS_PROCESS(AtDriver);
    explicit AtDriver(sc_module_name n) : sc_module(n), socket("socket"), end_resp_peq(this, &AtDriver::send_end_resp) {
        socket.register_nb_transport_bw(this, &AtDriver::bw);
        SC_THREAD(run);
    }
    void add(tlm::tlm_command cmd, uint64_t addr, sc_time at) {
        items.emplace_back();
        items.back().cmd = cmd;
        items.back().addr = addr;
        items.back().at = at;
        for (int i = 0; i < 64; ++i) items.back().data[i] = uint8_t(addr + i);
    }
    void run() {
        if (start_delay > SC_ZERO_TIME) wait(start_delay);
        for (auto& it : items) {
            prepare_line(it.gp, it.cmd, it.addr, it.data);
            by_gp[&it.gp] = &it;
            tlm::tlm_phase ph = tlm::BEGIN_REQ;
            sc_time d = it.at > sc_time_stamp() ? it.at - sc_time_stamp() : SC_ZERO_TIME;
            EXPECT_EQ(socket->nb_transport_fw(it.gp, ph, d), tlm::TLM_ACCEPTED);
            wait(end_req_ev);  // the base protocol: no new request before END_REQ
        }
    }
    tlm::tlm_sync_enum bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
        Item* it = by_gp.at(&gp);
        if (ph == tlm::END_REQ) {
            it->end_req = sc_time_stamp() + d;
            end_req_ev.notify(d);
            return tlm::TLM_ACCEPTED;
        }
        EXPECT_EQ(ph, tlm::BEGIN_RESP);
        it->begin_resp = sc_time_stamp() + d;
        EXPECT_EQ(gp.get_response_status(), tlm::TLM_OK_RESPONSE);
        if (hold_resp == SC_ZERO_TIME) return tlm::TLM_COMPLETED;
        end_resp_peq.notify(gp, tlm::END_RESP, hold_resp);
        return tlm::TLM_ACCEPTED;
    }
    void send_end_resp(tlm::tlm_generic_payload& gp, const tlm::tlm_phase&) {
        tlm::tlm_phase ph = tlm::END_RESP;
        sc_time d = SC_ZERO_TIME;
        socket->nb_transport_fw(gp, ph, d);
    }
};

struct AtBench : sc_module {
    AtMemoryBus bus;
    std::vector<std::unique_ptr<AtDriver>> drivers;
    AtBench(sc_module_name n, int initiators) : sc_module(n), bus("bus", 1 << 16, kSlot, kLat) {
        for (int i = 0; i < initiators; ++i) {
            drivers.push_back(std::make_unique<AtDriver>(("d" + std::to_string(i)).c_str()));
            drivers.back()->socket.bind(bus.clients);
        }
    }
};

// The LT bus's completions for the same arrivals, in the given call order.
std::vector<sc_time> lt_completions(const std::vector<std::pair<tlm::tlm_command, sc_time>>& calls) {
    // A fresh LT bus cannot be elaborated here (one elaboration a process), so
    // this is MemoryBus's own booking rule on a SlotCalendar: start = first
    // free gap at or after arrival; read done = start + slot + latency.
    SlotCalendar cal;
    std::vector<sc_time> done;
    for (auto& c : calls) {
        sc_time s = cal.book(c.second, kSlot, SC_ZERO_TIME);
        done.push_back(s + kSlot + (c.first == tlm::TLM_READ_COMMAND ? kLat : SC_ZERO_TIME));
    }
    return done;
}

}  // namespace

TEST(AtMemoryBus, BackToBackRequestsOfOneInitiator) {
    auto* b = new AtBench("b", 1);
    for (int i = 0; i < 4; ++i) b->drivers[0]->add(tlm::TLM_READ_COMMAND, 64u * i, SC_ZERO_TIME);
    sc_start();
    std::vector<std::pair<tlm::tlm_command, sc_time>> calls;
    for (int i = 0; i < 4; ++i) calls.push_back({tlm::TLM_READ_COMMAND, SC_ZERO_TIME});
    auto lt = lt_completions(calls);
    for (int i = 0; i < 4; ++i) {
        const auto& it = b->drivers[0]->items[size_t(i)];
        EXPECT_EQ(it.end_req, double(i) * kSlot) << i;
        EXPECT_EQ(it.begin_resp, double(i + 1) * kSlot + kLat) << i;
        EXPECT_EQ(it.begin_resp, lt[size_t(i)]) << "LT and AT agree when requests come in time order";
    }
    EXPECT_EQ(b->bus.granted(), 4u);
    EXPECT_EQ(b->bus.busy_time(), 4.0 * kSlot);
}

TEST(AtMemoryBus, SameInstantRequestsWaitAndAlternate) {
    auto* b = new AtBench("b", 2);
    for (int i = 0; i < 3; ++i) {
        b->drivers[0]->add(tlm::TLM_READ_COMMAND, 0x1000u + 64u * i, SC_ZERO_TIME);
        b->drivers[1]->add(tlm::TLM_READ_COMMAND, 0x2000u + 64u * i, SC_ZERO_TIME);
    }
    sc_start();
    // Grants alternate d0, d1, d0, d1, ... one slot apart: the port accepts a
    // request only when it is free.
    std::vector<sc_time> grants;
    for (int i = 0; i < 3; ++i) {
        const sc_time a = b->drivers[0]->items[size_t(i)].end_req, c = b->drivers[1]->items[size_t(i)].end_req;
        EXPECT_EQ(c - a, kSlot) << i;
        EXPECT_EQ(a, double(2 * i) * kSlot) << i;
        grants.push_back(a);
        grants.push_back(c);
    }
    for (size_t i = 1; i < grants.size(); ++i) EXPECT_EQ(grants[i] - grants[i - 1], kSlot);
    // Data came from the addresses asked for.
    for (int i = 0; i < 3; ++i) EXPECT_EQ(b->drivers[1]->items[size_t(i)].gp.get_address(), 0x2000u + 64u * i);
    EXPECT_GE(b->bus.max_waiting(), 1u);
}

// memory.bus_queue_depth=2: one shared FIFO of two requests at the bus. END_REQ
// comes when a request enters the FIFO, not at its grant, so an initiator may
// have a request queued while its previous one waits: d0's and d1's first
// requests enter at 0 and d0's is granted at 0 (FIFO order: it arrived first,
// a delta ahead); d0's second then enters at 0 too, before its grant at 2
// slots. Grants are back to back (6 requests: k * slot), and a request's
// END_REQ never comes more than two grants before its own (the FIFO's depth).
TEST(AtMemoryBus, SharedQueueTakesRequestsAtEntry) {
    auto* b = new AtBench("b", 2);
    b->bus.set_shared_queue(2);
    for (int i = 0; i < 3; ++i) {
        b->drivers[0]->add(tlm::TLM_READ_COMMAND, 0x1000u + 64u * i, SC_ZERO_TIME);
        b->drivers[1]->add(tlm::TLM_READ_COMMAND, 0x2000u + 64u * i, SC_ZERO_TIME);
    }
    sc_start();
    std::vector<sc_time> grants;
    bool early_end_req = false;
    for (auto& d : b->drivers)
        for (auto& it : d->items) {
            const sc_time grant = it.begin_resp - kSlot - kLat;
            grants.push_back(grant);
            EXPECT_LE(it.end_req, grant);
            EXPECT_LE(grant - it.end_req, 2.0 * kSlot) << "at most two requests ahead in the FIFO";
            early_end_req = early_end_req || it.end_req < grant;
        }
    EXPECT_TRUE(early_end_req) << "END_REQ at entry, before the grant";
    std::sort(grants.begin(), grants.end());
    for (size_t k = 0; k < grants.size(); ++k) EXPECT_EQ(grants[k], double(k) * kSlot) << k;
    EXPECT_LE(b->bus.max_waiting(), 2u);
    // Each initiator's own requests leave in its order.
    for (auto& d : b->drivers)
        for (size_t i = 1; i < d->items.size(); ++i) EXPECT_GT(d->items[i].begin_resp, d->items[i - 1].begin_resp);
}

TEST(AtMemoryBus, TimeOrderBeatsCallOrder) {
    auto* b = new AtBench("b", 2);
    // d0 calls first (at time 0) for 50 ns; d1 calls a delta later for 10 ns.
    b->drivers[0]->add(tlm::TLM_READ_COMMAND, 0x1000, ns(50));
    b->drivers[1]->add(tlm::TLM_READ_COMMAND, 0x2000, ns(10));
    sc_start();
    const auto &x = b->drivers[0]->items[0], &y = b->drivers[1]->items[0];
    EXPECT_EQ(y.end_req, ns(10));
    EXPECT_EQ(y.begin_resp, ns(10) + kSlot + kLat);
    EXPECT_EQ(x.end_req, ns(10) + kSlot) << "waited for the port";
    EXPECT_EQ(x.begin_resp, ns(10) + 2.0 * kSlot + kLat);
    // The LT calendar, booking in call order, cannot move the 50 ns slot: the
    // 10 ns request does not fit the 40 ns gap before it and goes after.
    auto lt = lt_completions({{tlm::TLM_READ_COMMAND, ns(50)}, {tlm::TLM_READ_COMMAND, ns(10)}});
    EXPECT_EQ(lt[0], ns(50) + kSlot + kLat);
    EXPECT_EQ(lt[1], ns(50) + 2.0 * kSlot + kLat);
    EXPECT_LT(y.begin_resp, lt[1]);
    // The bus is busy for the same total time either way.
    EXPECT_EQ(b->bus.busy_time(), 2.0 * kSlot);
}

TEST(AtMemoryBus, WritesArePostedAndLand) {
    auto* b = new AtBench("b", 1);
    b->drivers[0]->add(tlm::TLM_WRITE_COMMAND, 0x3000, ns(5));
    b->drivers[0]->add(tlm::TLM_READ_COMMAND, 0x3000, ns(5));
    sc_start();
    const auto &w = b->drivers[0]->items[0], &r = b->drivers[0]->items[1];
    EXPECT_EQ(w.end_req, ns(5));
    EXPECT_EQ(w.begin_resp, ns(5) + kSlot) << "posted: no memory latency";
    EXPECT_EQ(r.end_req, ns(5) + kSlot);
    EXPECT_EQ(r.begin_resp, ns(5) + 2.0 * kSlot + kLat);
    for (int i = 0; i < 64; ++i) {
        EXPECT_EQ(b->bus.data()[0x3000 + i], uint8_t(0x3000 + i));
        EXPECT_EQ(r.data[i], uint8_t(0x3000 + i)) << "the read sees the write granted before it";
    }
}

TEST(AtMemoryBus, HeldEndRespDelaysTheNextResponse) {
    auto* b = new AtBench("b", 1);
    b->drivers[0]->hold_resp = ns(500);
    for (int i = 0; i < 3; ++i) b->drivers[0]->add(tlm::TLM_WRITE_COMMAND, 64u * i, SC_ZERO_TIME);
    sc_start();
    const auto& it = b->drivers[0]->items;
    EXPECT_EQ(it[0].begin_resp, kSlot);
    // Requests still flow (END_REQ one slot apart), responses one at a time.
    EXPECT_EQ(it[1].end_req, kSlot);
    EXPECT_EQ(it[2].end_req, 2.0 * kSlot);
    EXPECT_EQ(it[1].begin_resp, kSlot + ns(500));
    EXPECT_EQ(it[2].begin_resp, kSlot + ns(1000));
}

namespace {
struct BridgeBench : sc_module {
    MemPort port{"port"};
    AtBridge bridge{"bridge"};
    AtMemoryBus bus{"bus", 1 << 16, kSlot, kLat};
    std::vector<Access> got;
    std::vector<sc_time> returned;  // kernel time when b_transport returned (the bridge waits)
    uint8_t buf[64];
    SC_HAS_PROCESS(BridgeBench);
    explicit BridgeBench(sc_module_name n) : sc_module(n) {
        port.socket.bind(bridge.target);
        bridge.initiator.bind(bus.clients);
        SC_THREAD(run);
    }
    void run() {
        uint8_t w[64];
        for (int i = 0; i < 64; ++i) w[i] = uint8_t(200 - i);
        got.push_back(port.write(0x100, w, 64, ns(100)));
        returned.push_back(sc_time_stamp());
        got.push_back(port.read(0x100, buf, 64, sc_time_stamp() + ns(20)));
        returned.push_back(sc_time_stamp());
    }
};
}  // namespace

TEST(AtMemoryBus, LtCallerThroughTheBridge) {
    auto* b = new BridgeBench("b");
    sc_start();
    ASSERT_EQ(b->got.size(), 2u);
    EXPECT_EQ(b->got[0].status, tlm::TLM_OK_RESPONSE);
    EXPECT_EQ(b->got[1].status, tlm::TLM_OK_RESPONSE);
    // No decoupling: the bridge waits for the annotated time and the response,
    // so the caller returns at the completion with nothing left annotated.
    EXPECT_EQ(b->returned[0], ns(100) + kSlot);
    EXPECT_EQ(b->returned[1], ns(100) + kSlot + ns(20) + kSlot + kLat);
    for (int i = 0; i < 64; ++i) EXPECT_EQ(b->buf[i], uint8_t(200 - i));
}
