// Block testbench of CodecUnit (tlm/codec_unit.h): driver port -> CodecUnit ->
// Memory (depth) and Memory (tile table). Expected values are worked by hand
// from the configured cycles (1 GHz: one cycle = 1 ns).
//   RAW: lines pass through unchanged, no time; placement "none"
//   post: a write-back compresses (latency 4, a tile every 10 cycles: three
//         back-to-back write-backs finish at +4, +14, +24), writes only the
//         lines the mode needs and updates the header; a failure is stored RAW
//   post: a fill reads the header, then only the compressed lines, then
//         decompresses (latency 2, a tile every 5 cycles); a cleared tile
//         reads no depth data; debug reads decode
//   functional timing adds no time and gives the same data and headers
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "rtl_models/tile_table.h"
#include "testbench/blocks/tb_util.h"
#include "tlm/cache_block.h"
#include "tlm/codec_unit.h"
#include "tlm/memory.h"
#include "tlm/system.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

// A codec whose result is known by hand: mode 1 = every word equal (1 line:
// the word), mode 2 = every word below 2^16 (16 bits a sample); else RAW.
class SplatCodec : public TileCodec {
public:
    const char* name() const override { return "splat"; }
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override {
        CompressResult r;
        bool same = true, small = true;
        for (uint32_t i = 0; i < ctx.n; ++i) {
            same = same && in.words[i] == in.words[0];
            small = small && in.words[i] < 0x10000u;
        }
        if (same) {
            std::memcpy(out, &in.words[0], 4);
            r = {true, 1, 1};
        } else if (small && ctx.n * 2 < ctx.n * 4) {
            for (uint32_t i = 0; i < ctx.n; ++i) std::memcpy(out + 2 * i, &in.words[i], 2);
            r = {true, 2, ctx.n * 2 / kLineBytes};
        }
        return r;
    }
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode, TileSamples& out) override {
        if (mode == 1 && lines == 1) {
            uint32_t w;
            std::memcpy(&w, in, 4);
            std::fill(out.words, out.words + ctx.n, w);
            return true;
        }
        if (mode == 2 && lines == ctx.n * 2 / kLineBytes) {
            for (uint32_t i = 0; i < ctx.n; ++i) {
                uint16_t h;
                std::memcpy(&h, in + 2 * i, 2);
                out.words[i] = h;
            }
            return true;
        }
        return false;
    }
};

constexpr int kW = 32, kH = 16;  // 4 x 2 tiles of 8x8 pixels at 1 spp: 64 samples, 4 lines, 256 bytes

Config bench_config(const char* codec, const char* placement, bool timed) {
    Config c;
    c.scene.spp = 1;
    c.codec.name = codec;
    c.codec.placement = placement;
    c.codec.compress_cycles = 4;
    c.codec.compress_interval_cycles = 10;
    c.codec.decompress_cycles = 2;
    c.codec.decompress_interval_cycles = 5;
    c.timing.mode = timed ? "lt" : "functional";
    c.timing.clock_mhz = 1000;
    return c;
}

struct CodecBench : sc_module {
    Config cfg;
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    MemPort port{"port"};
    CodecUnit codec;
    Memory mem, tt;
    std::function<void()> body;
    bool finished = false;
    SC_HAS_PROCESS(CodecBench);
    CodecBench(sc_module_name n, const Config& c, std::unique_ptr<TileCodec> tc, std::function<void()> b)
        : sc_module(n), cfg(c), geo(make_tile_geometry(c, kW, kH)), map(geo), pattern(1, 1),
          codec("codec", cfg, map, pattern, geo, &globals, std::move(tc)),
          mem("mem", map.end, sc_time(25, SC_NS)), tt("tt", map.end, SC_ZERO_TIME), body(std::move(b)) {
        port.socket.bind(codec.from_cache);
        codec.to_memory.bind(mem.target);
        codec.to_tile_table.bind(tt.target);
        const uint32_t h = TileHeader{}.pack();  // fast clear
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(tt.data() + map.header_addr(i), &h, 4);
        SC_THREAD(run);
    }
    void run() {
        body();
        finished = true;
    }
    TileHeader header(uint32_t tile) const {
        uint32_t w;
        std::memcpy(&w, tt.data() + map.header_addr(tile), 4);
        return TileHeader::unpack(w);
    }
};

std::vector<uint32_t> tile_words(int kind) {
    std::vector<uint32_t> w(64);
    std::mt19937 rng(11);
    for (uint32_t i = 0; i < 64; ++i)
        w[i] = kind == 0 ? 0x123456u : kind == 1 ? 1000u + 7u * i : 0x10000u + (rng() & 0xffffffu);
    return w;
}

void post_round_trip(bool timed) {
    std::vector<std::vector<uint32_t>> in = {tile_words(0), tile_words(1), tile_words(2)};
    std::vector<std::vector<uint32_t>> back(4, std::vector<uint32_t>(64, 0));
    std::vector<Access> wr, rd;
    uint64_t writes_after_wb = 0, reads_before_fill = 0;
    std::vector<uint32_t> dbg(16);
    std::unique_ptr<CodecBench> b;
    b = std::make_unique<CodecBench>("bench", bench_config("splat", "post", timed), std::make_unique<SplatCodec>(), [&] {
        wait(10, SC_NS);
        const sc_time t0 = sc_time_stamp();
        for (uint32_t k = 0; k < 3; ++k) wr.push_back(b->port.write(b->map.tile_addr(k), in[k].data(), 256, t0));
        writes_after_wb = b->mem.writes();
        wait(190, SC_NS);
        const sc_time t1 = sc_time_stamp();
        reads_before_fill = b->mem.reads();
        for (uint32_t k = 0; k < 4; ++k) rd.push_back(b->port.read(b->map.tile_addr(k), back[k].data(), 256, t1));
        EXPECT_EQ(b->port.debug_read(b->map.tile_addr(1) + 64, dbg.data(), 64), 64u);
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    const sc_time t0 = ns(10), t1 = ns(200);
    for (auto& a : wr) EXPECT_EQ(a.status, tlm::TLM_OK_RESPONSE);
    for (auto& a : rd) EXPECT_EQ(a.status, tlm::TLM_OK_RESPONSE);
    // Write-backs: the compressor takes a tile every 10 cycles, 4 cycles each;
    // the line writes are posted and the header memory has no latency.
    const sc_time wb[3] = {t0 + ns(4), t0 + ns(14), t0 + ns(24)};
    // Fills: header (0 ns), lines (25 ns), then the decompressor (a tile every 5, 2 each);
    // RAW needs no decompression, a cleared tile no data at all.
    const sc_time fill[4] = {t1 + ns(27), t1 + ns(32), t1 + ns(25), t1};
    for (int k = 0; k < 3; ++k) EXPECT_EQ(wr[size_t(k)].done, timed ? wb[k] : t0) << k << " " << str(wr[size_t(k)].done);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(rd[size_t(k)].done, timed ? fill[k] : t1) << k << " " << str(rd[size_t(k)].done);
    // Only the lines each mode needs went to memory: 1 + 2 + 4 (RAW).
    EXPECT_EQ(writes_after_wb, 7u);
    EXPECT_EQ(b->mem.reads() - reads_before_fill, 7u);
    uint32_t w0;
    std::memcpy(&w0, b->mem.data() + b->map.tile_addr(0), 4);
    EXPECT_EQ(w0, 0x123456u);
    // Headers: mode and line count; the failed tile RAW at full size; untouched tiles still clear.
    EXPECT_EQ(b->header(0), (TileHeader{false, 1, 1}));
    EXPECT_EQ(b->header(1), (TileHeader{false, 2, 2}));
    EXPECT_EQ(b->header(2), (TileHeader{false, 0, 0}));
    for (uint32_t k = 3; k < 8; ++k) EXPECT_TRUE(b->header(k).clear) << k;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(back[size_t(k)], in[size_t(k)]) << k;
    EXPECT_EQ(back[3], std::vector<uint32_t>(64, clear_word(DepthFormat::Unorm24)));
    EXPECT_EQ(dbg, std::vector<uint32_t>(in[1].begin() + 16, in[1].begin() + 32));
    nlohmann::json st;
    b->codec.report(st);
    EXPECT_EQ(st["codec.placement"], "post");
    EXPECT_EQ(st["codec.compress_calls"], 3);
    EXPECT_EQ(st["codec.compress_ok"], 2);
    EXPECT_EQ(st["codec.compress_failures"], 1);
    EXPECT_EQ(st["codec.decompress_calls"], 2);
    EXPECT_EQ(st["codec.post_clear_fills"], 1);
    // Port accounting: 3 x 10 ns booked on the compressor, of which the 2nd waited 10, the 3rd 20.
    EXPECT_DOUBLE_EQ(st["codec.compress_port.busy_ns"].get<double>(), timed ? 30.0 : 0.0);
    EXPECT_DOUBLE_EQ(st["codec.compress_port.wait_ns"].get<double>(), timed ? 30.0 : 0.0);
    EXPECT_DOUBLE_EQ(st["codec.decompress_port.wait_ns"].get<double>(), timed ? 5.0 : 0.0);
}

}  // namespace

TEST(CodecUnitTb, PostCacheQueuesCompressionsAndUpdatesHeaders) { post_round_trip(true); }
TEST(CodecUnitTb, PostCacheFunctionalAddsNoTime) { post_round_trip(false); }

TEST(CodecUnitTb, RawPassesLinesThroughUnchanged) {
    const int kLines = 8;
    const uint64_t addr[kLines] = {0, 64, 640, 1024, 1536, 1600, 1792, 2048 - 64};
    std::vector<std::vector<uint8_t>> data(kLines, std::vector<uint8_t>(64));
    std::mt19937 rng(5);
    for (auto& d : data)
        for (auto& v : d) v = uint8_t(rng());
    std::vector<Access> wr, rd;
    std::vector<std::vector<uint8_t>> back(kLines, std::vector<uint8_t>(64, 0)), dbg(kLines, std::vector<uint8_t>(64, 0));
    std::unique_ptr<CodecBench> b;
    b = std::make_unique<CodecBench>("bench", bench_config("raw", "pre", true), nullptr, [&] {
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
    EXPECT_EQ(b->mem.writes(), uint64_t(kLines));
    EXPECT_EQ(b->mem.reads(), uint64_t(kLines));
    EXPECT_EQ(b->tt.reads() + b->tt.writes(), 0u);  // RAW never touches the tile table
    EXPECT_STREQ(b->codec.placement(), "none");     // whatever placement is configured
    EXPECT_STREQ(b->codec.codec().name(), "raw");
    nlohmann::json st;
    b->codec.report(st);
    EXPECT_EQ(st["codec.name"], "raw");
    EXPECT_EQ(st["codec.placement"], "none");
    EXPECT_EQ(st["codec.lines_forwarded"], 2 * kLines);
    EXPECT_EQ(st["codec.compress_calls"], 0);
    EXPECT_EQ(st["codec.decompress_calls"], 0);
}

namespace {

// Hybrid: driver (as the depth unit) -> depth cache (4 lines of 64 B, fully
// associative, LRU) -> memory; the codec's eviction hook sits on the cache.
struct HybridBench : sc_module {
    Config cfg;
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    MemPort port{"port"};
    CacheBlock cache;
    CodecUnit codec;
    Memory mem, tt;
    std::function<void()> body;
    bool finished = false;
    SC_HAS_PROCESS(HybridBench);
    static CacheConfig tiny() { return CacheConfig{1, 0, 1, 64}; }  // 1 kB: 16 lines
    HybridBench(sc_module_name n, std::function<void()> b)
        : sc_module(n), cfg(bench_config("splat", "hybrid", true)), geo(make_tile_geometry(cfg, kW, kH)), map(geo),
          pattern(1, 1), cache("cache", tiny(), 1000, true, 64),
          codec("codec", cfg, map, pattern, geo, &globals, std::make_unique<SplatCodec>()),
          mem("mem", map.end, sc_time(25, SC_NS)), tt("tt", map.end, SC_ZERO_TIME), body(std::move(b)) {
        port.socket.bind(cache.target);
        codec.to_memory.bind(cache.target);
        cache.to_memory.bind(mem.target);
        codec.to_tile_table.bind(tt.target);
        codec.attach_depth_cache(&cache);
        const uint32_t raw = TileHeader{false, 0, 0}.pack();  // every tile RAW (failed before)
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(tt.data() + map.header_addr(i), &raw, 4);
        SC_THREAD(run);
    }
    void run() {
        body();
        finished = true;
    }
    TileHeader header(uint32_t tile) const {
        uint32_t w;
        std::memcpy(&w, tt.data() + map.header_addr(tile), 4);
        return TileHeader::unpack(w);
    }
};

}  // namespace

TEST(CodecUnitTb, HybridCompressesAWhollyPresentRawTileOnEviction) {
    // Tile 0: four RAW lines of one value, all in the cache. Tile 1: three of
    // its four lines. Then 9 lines of tiles 2-4 push tile 0 out first (LRU), then tile 1.
    std::vector<uint32_t> same(16, 0x4242u), other(16);
    for (uint32_t i = 0; i < 16; ++i) other[i] = 0x7000u + i;
    std::unique_ptr<HybridBench> b;
    uint64_t writes_after_tile0 = 0;
    TileHeader h0_after;
    b = std::make_unique<HybridBench>("hybrid", [&] {
        wait(1, SC_NS);
        const MemoryMap& m = b->map;
        for (uint32_t l = 0; l < 4; ++l) b->port.write(m.tile_addr(0) + 64 * l, same.data(), 64, sc_time_stamp());
        for (uint32_t l = 0; l < 3; ++l) b->port.write(m.tile_addr(1) + 64 * l, other.data(), 64, sc_time_stamp());
        for (uint32_t k = 0; k < 9; ++k)  // 7 + 9 = 16 lines: the cache is full, nothing evicted yet
            b->port.write(m.tile_addr(2 + k / 4) + 64 * (k % 4), other.data(), 64, sc_time_stamp());
        EXPECT_EQ(b->mem.writes(), 0u);
        b->port.write(m.tile_addr(5), other.data(), 64, sc_time_stamp());  // evicts tile 0 line 0
        writes_after_tile0 = b->mem.writes();
        h0_after = b->header(0);
        // Tile 0's dropped lines left 3 free slots; the 4th write evicts line 0 of tile 1.
        for (uint32_t l = 1; l < 4; ++l) b->port.write(m.tile_addr(5) + 64 * l, other.data(), 64, sc_time_stamp());
        EXPECT_EQ(b->mem.writes(), 1u);
        b->port.write(m.tile_addr(6), other.data(), 64, sc_time_stamp());
    });
    sc_start();
    ASSERT_TRUE(b->finished);
    // Tile 0 left as one compressed line (SplatCodec mode 1) instead of four RAW lines.
    EXPECT_EQ(writes_after_tile0, 1u);
    EXPECT_EQ(h0_after, (TileHeader{false, 1, 1}));
    uint32_t w;
    std::memcpy(&w, b->mem.data() + b->map.tile_addr(0), 4);
    EXPECT_EQ(w, 0x4242u);
    // Its other three lines were dropped, not written back; tile 1 was not
    // wholly present, so its line went back RAW as usual.
    EXPECT_EQ(b->mem.writes(), 2u);
    EXPECT_EQ(b->header(1), (TileHeader{false, 0, 0}));
    EXPECT_EQ(0, std::memcmp(b->mem.data() + b->map.tile_addr(1), other.data(), 64));
    nlohmann::json st;
    b->codec.report(st);
    EXPECT_EQ(st["codec.hybrid.evictions_peeked"], 2);
    EXPECT_EQ(st["codec.hybrid.compressed_on_eviction"], 1);
    EXPECT_EQ(st["codec.hybrid.tile_not_present"], 1);
    EXPECT_EQ(b->cache.dropped(), 4u);
    EXPECT_EQ(b->cache.writebacks(), 1u);
}
