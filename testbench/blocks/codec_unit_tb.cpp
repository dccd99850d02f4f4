// Block testbench of CodecUnit (tlm/codec_unit.h) with the RAW codec: driver
// port -> CodecUnit -> Memory.
//   lines written arrive unchanged in memory, reads return them unchanged
//   RAW adds no time (read = memory latency, write posted)
//   placement() is "none" for RAW whatever the configured placement
//   debug transport passes through; stats count forwarded lines, no codec calls
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "testbench/blocks/tb_util.h"
#include "tlm/codec_unit.h"
#include "tlm/memory.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

Config::Codec raw_codec(const char* placement) {
    Config::Codec c;
    c.name = "raw";
    c.placement = placement;
    return c;
}

struct CodecBench : sc_module {
    MemPort port{"port"};
    CodecUnit post{"codec_post", raw_codec("post")};
    CodecUnit pre{"codec_pre", raw_codec("pre")};
    Memory mem{"mem", 16 * 1024, sc_time(25, SC_NS)};
    MemPort pre_port{"pre_port"};
    Memory pre_mem{"pre_mem", 4096, SC_ZERO_TIME};
    std::function<void()> body;
    bool finished = false;
    SC_HAS_PROCESS(CodecBench);
    CodecBench(sc_module_name n, std::function<void()> b) : sc_module(n), body(std::move(b)) {
        port.socket.bind(post.from_cache);
        post.to_memory.bind(mem.target);
        pre_port.socket.bind(pre.from_cache);
        pre.to_memory.bind(pre_mem.target);
        SC_THREAD(run);
    }
    void run() {
        body();
        finished = true;
    }
};

}  // namespace

TEST(CodecUnitTb, RawPassesLinesThroughUnchanged) {
    const int kLines = 8;
    const uint64_t addr[kLines] = {0, 64, 640, 1024, 4096, 8192, 12288, 16384 - 64};
    std::vector<std::vector<uint8_t>> data(kLines, std::vector<uint8_t>(64));
    std::mt19937 rng(5);
    for (auto& d : data)
        for (auto& v : d) v = uint8_t(rng());
    std::vector<Access> wr, rd;
    std::vector<std::vector<uint8_t>> back(kLines, std::vector<uint8_t>(64, 0)), dbg(kLines, std::vector<uint8_t>(64, 0));
    std::unique_ptr<CodecBench> b;
    b = std::make_unique<CodecBench>("codec_bench", [&] {
        wait(3, SC_NS);
        const sc_time t = sc_time_stamp() + ns(4);
        for (int i = 0; i < kLines; ++i) wr.push_back(b->port.write(addr[i], data[size_t(i)].data(), 64, t));
        for (int i = 0; i < kLines; ++i) rd.push_back(b->port.read(addr[i], back[size_t(i)].data(), 64, t));
        for (int i = 0; i < kLines; ++i) EXPECT_EQ(b->port.debug_read(addr[i], dbg[size_t(i)].data(), 64), 64u);
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    const sc_time t = ns(7);
    for (int i = 0; i < kLines; ++i) {
        SCOPED_TRACE("line at " + std::to_string(addr[i]));
        EXPECT_EQ(wr[size_t(i)].status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(rd[size_t(i)].status, tlm::TLM_OK_RESPONSE);
        EXPECT_EQ(0, std::memcmp(b->mem.data() + addr[i], data[size_t(i)].data(), 64));
        EXPECT_EQ(back[size_t(i)], data[size_t(i)]);
        EXPECT_EQ(dbg[size_t(i)], data[size_t(i)]);
        EXPECT_EQ(wr[size_t(i)].done, t) << str(wr[size_t(i)].done);
        EXPECT_EQ(rd[size_t(i)].done, t + ns(25)) << str(rd[size_t(i)].done);
    }
    // Nothing else in memory was touched.
    uint64_t nonzero = 0;
    for (uint64_t a = 0; a < b->mem.size(); ++a) nonzero += b->mem.data()[a] != 0;
    uint64_t expect_nonzero = 0;
    for (auto& d : data)
        for (auto v : d) expect_nonzero += v != 0;
    EXPECT_EQ(nonzero, expect_nonzero);
    EXPECT_EQ(b->mem.writes(), uint64_t(kLines));
    EXPECT_EQ(b->mem.reads(), uint64_t(kLines));

    EXPECT_STREQ(b->post.placement(), "none");
    EXPECT_STREQ(b->pre.placement(), "none");
    EXPECT_STREQ(b->post.codec().name(), "raw");
    nlohmann::json st;
    b->post.report(st);
    EXPECT_EQ(st["codec.name"], "raw");
    EXPECT_EQ(st["codec.placement"], "none");
    EXPECT_EQ(st["codec.lines_forwarded"], 2 * kLines);
    EXPECT_EQ(st["codec.compress_calls"], 0);
    EXPECT_EQ(st["codec.decompress_calls"], 0);

    // The RAW codec reads a tile back from memory as its little-endian words.
    std::vector<uint32_t> words(32);
    ASSERT_TRUE(raw_load(b->mem.data() + 4096, 0, words.data(), 32));
    for (int i = 0; i < 16; ++i) {
        uint32_t w;
        std::memcpy(&w, data[4].data() + 4 * i, 4);
        EXPECT_EQ(words[size_t(i)], w) << i;
    }
}
