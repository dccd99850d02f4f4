// Memory block with the DRAM timing model behind it: a driver thread sends
// reads and writes through a socket; the checker compares completion times
// with the device figures computed from the preset's timings.
#include <gtest/gtest.h>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "tlm/memory.h"

using namespace stochz;
using namespace sc_core;

namespace {
struct Driver : sc_module {
    tlm_utils::simple_initiator_socket<Driver> out{"out"};
    std::vector<std::pair<uint64_t, bool>> requests;  // address, write
    std::vector<sc_time> arrivals, done;
    SC_HAS_PROCESS(Driver);
    explicit Driver(sc_module_name n) : sc_module(n) { SC_THREAD(run); }
    void run() {
        uint8_t buf[64] = {};
        for (size_t i = 0; i < requests.size(); ++i) {
            wait(arrivals[i] - sc_time_stamp());
            tlm::tlm_generic_payload gp;
            gp.set_command(requests[i].second ? tlm::TLM_WRITE_COMMAND : tlm::TLM_READ_COMMAND);
            gp.set_address(requests[i].first);
            gp.set_data_ptr(buf);
            gp.set_data_length(64);
            gp.set_streaming_width(64);
            sc_time d = SC_ZERO_TIME;
            out->b_transport(gp, d);
            EXPECT_EQ(gp.get_response_status(), tlm::TLM_OK_RESPONSE);
            done.push_back(sc_time_stamp() + d);
        }
    }
};
}  // namespace

TEST(MemoryDramTb, ReadLatenciesFollowTheRowBufferState) {
    DramConfig cfg = DramConfig::from(DramTiming::DDR4_2400(), 1);
    Memory mem("memory", 1 << 24, cfg, true);
    Driver drv("driver");
    drv.out.bind(mem.target);
    DramModel probe(cfg);  // only to decode addresses and read the timing figures
    const DramTiming& t = cfg.timing;
    // Two lines of the same row, then a line of another row in the same bank.
    const uint64_t a = 0, b = 64 * cfg.channels;  // next column
    DramAddress da = probe.decode(a);
    uint64_t c = 0;
    for (uint64_t x = 64; x < (1u << 24); x += 64) {
        DramAddress dx = probe.decode(x);
        if (dx.channel == da.channel && dx.bank == da.bank && dx.row != da.row) { c = x; break; }
    }
    ASSERT_NE(c, 0u);
    drv.requests = {{a, false}, {b, false}, {c, false}, {a + 128 * 64, true}};
    drv.arrivals = {sc_time(1000, SC_NS), sc_time(2000, SC_NS), sc_time(3000, SC_NS), sc_time(4000, SC_NS)};
    sc_start();
    ASSERT_EQ(drv.done.size(), 4u);
    auto ns = [](uint64_t ps) { return sc_time(double(ps), SC_PS); };
    EXPECT_EQ(drv.done[0] - drv.arrivals[0], ns(t.closed_ps()));    // closed bank: ACT + RD
    EXPECT_EQ(drv.done[1] - drv.arrivals[1], ns(t.hit_ps()));       // open row: RD only
    EXPECT_EQ(drv.done[2] - drv.arrivals[2], ns(t.conflict_ps()));  // PRE + ACT + RD
    EXPECT_EQ(drv.done[3], drv.arrivals[3]);                        // writes are posted
    EXPECT_NEAR((drv.done[1] - drv.arrivals[1]).to_seconds() * 1e9, 16.7, 0.05);  // the DDR4-2400 figures
    EXPECT_NEAR((drv.done[2] - drv.arrivals[2]).to_seconds() * 1e9, 43.3, 0.05);
    nlohmann::json st;
    mem.report(st);
    EXPECT_EQ(st["memory.dram.row_hits"], 1);
    EXPECT_EQ(st["memory.dram.row_conflicts"], 1);
    EXPECT_EQ(mem.reads(), 3u);
    EXPECT_EQ(mem.writes(), 1u);
}
