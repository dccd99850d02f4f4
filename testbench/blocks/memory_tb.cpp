// Block testbench of Memory (tlm/memory.h): driver thread -> Memory -> checks.
//   reads return the bytes written (any length, any alignment)
//   a read adds the access latency to the annotated delay; a write is posted
//   out-of-range and wrapping addresses -> TLM_ADDRESS_ERROR_RESPONSE, nothing changes
//   byte enables -> TLM_BYTE_ENABLE_ERROR_RESPONSE
//   transport_dbg sees the same store; reads()/writes() count successful accesses only
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/memory.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

constexpr uint64_t kBytes = 4096;
const sc_time kLatency = sc_time(37, SC_NS);

struct MemoryBench : sc_module {
    MemPort port{"port"};
    Memory mem{"mem", kBytes, kLatency};
    bool finished = false;

    SC_HAS_PROCESS(MemoryBench);
    explicit MemoryBench(sc_module_name n) : sc_module(n) {
        port.socket.bind(mem.target);
        SC_THREAD(run);
    }

    void run() {
        wait(10, SC_NS);  // delays are relative to a non-zero now
        const sc_time now = sc_time_stamp();
        std::vector<uint8_t> pat(64);
        for (int i = 0; i < 64; ++i) pat[size_t(i)] = uint8_t(0x30 + i * 7);

        // Posted write: the annotated delay is unchanged.
        Access w = port.write(256, pat.data(), 64, now + ns(5));
        EXPECT_EQ(w.status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(w.done, now + ns(5)) << str(w.done);
        EXPECT_EQ(0, std::memcmp(mem.data() + 256, pat.data(), 64));

        // Read back: same bytes, latency added.
        std::vector<uint8_t> back(64, 0);
        Access r = port.read(256, back.data(), 64, now + ns(5));
        EXPECT_EQ(r.status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(r.done, now + ns(5) + kLatency) << str(r.done);
        EXPECT_EQ(back, pat);

        // Unaligned partial read of the same bytes.
        uint8_t part[13] = {};
        r = port.read(256 + 21, part, 13, now);
        EXPECT_EQ(r.status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(r.done, now + kLatency);
        EXPECT_EQ(0, std::memcmp(part, pat.data() + 21, 13));

        // The last bytes of the store are in range.
        r = port.read(kBytes - 64, back.data(), 64, now);
        EXPECT_EQ(r.status, tlm::TLM_OK_RESPONSE);

        // Out of range: straddling the end, past the end, wrapping around 2^64.
        std::vector<uint8_t> junk(64, 0xEE);
        w = port.write(kBytes - 32, junk.data(), 64, now);
        EXPECT_EQ(w.status, tlm::TLM_ADDRESS_ERROR_RESPONSE);
        for (uint64_t a = kBytes - 32; a < kBytes; ++a) EXPECT_EQ(mem.data()[a], 0) << a;
        r = port.read(kBytes, back.data(), 1, now);
        EXPECT_EQ(r.status, tlm::TLM_ADDRESS_ERROR_RESPONSE);
        r = port.read(~uint64_t(0) - 15, back.data(), 64, now);
        EXPECT_EQ(r.status, tlm::TLM_ADDRESS_ERROR_RESPONSE);

        // Byte enables are not supported.
        uint8_t be[4] = {0xff, 0, 0xff, 0};
        Access e = port.access(tlm::TLM_WRITE_COMMAND, 0, junk.data(), 4, now, be, 4);
        EXPECT_EQ(e.status, tlm::TLM_BYTE_ENABLE_ERROR_RESPONSE);
        EXPECT_EQ(mem.data()[0], 0);

        // Debug transport sees the store.
        std::vector<uint8_t> dbg(64, 0);
        EXPECT_EQ(port.debug_read(256, dbg.data(), 64), 64u);
        EXPECT_EQ(dbg, pat);
        EXPECT_EQ(port.debug_read(kBytes - 8, dbg.data(), 64), 0u);
        finished = true;
    }
};

}  // namespace

TEST(MemoryTb, ReadsWritesLatencyAndErrors) {
    auto b = std::make_unique<MemoryBench>("memory_bench");
    sc_start();
    ASSERT_TRUE(b->finished);
    // Successful accesses only: 1 write; reads at 256, 277 and the last line.
    EXPECT_EQ(b->mem.writes(), 1u);
    EXPECT_EQ(b->mem.reads(), 3u);
    EXPECT_EQ(b->mem.size(), kBytes);
}
