// Unit tests of the small cores: tile-table header layout, the RAW codec,
// the depth unit's per-sample datapath against a plain loop, the hash.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "rtl_models/codec.h"
#include "rtl_models/depth_test_core.h"
#include "rtl_models/hash.h"
#include "rtl_models/tile_table.h"

using namespace stochz;

TEST(TileTable, HeaderBitLayout) {
    TileHeader h;
    EXPECT_EQ(h.pack(), 1u);  // a new header is cleared, RAW, full size
    h.clear = false; h.mode = 5; h.lines = 19;
    EXPECT_EQ(h.pack(), (5u << 1) | (19u << 5));
    h.mode = 15; h.lines = 255;  // a 256-line tile compressed to 255 lines still fits
    EXPECT_EQ(h.pack(), 0x1ffeu);
    for (uint32_t w = 0; w < (1u << 13); ++w) {
        EXPECT_EQ(TileHeader::unpack(w).pack(), w);
        EXPECT_TRUE(TileHeader::valid_word(w));
    }
    EXPECT_FALSE(TileHeader::valid_word(1u << 13));
}

TEST(RawCodec, RoundTripAndRejectsWhatItCannotDecode) {
    RawCodec c;
    std::mt19937 rng(3);
    for (uint32_t n : {16u, 64u, 256u, 1024u}) {
        std::vector<uint32_t> in(n), out(n);
        for (auto& w : in) w = rng();
        std::vector<uint8_t> bytes(n * 4);
        TileContext ctx;
        ctx.n = n;
        TileSamples ts_in, ts_out;
        ts_in.words = in.data();
        ts_out.words = out.data();
        CompressResult r = c.compress(ctx, ts_in, bytes.data());
        EXPECT_FALSE(r.ok);  // RAW never compresses
        EXPECT_EQ(r.lines, n * 4 / 64);
        ASSERT_TRUE(c.decompress(ctx, bytes.data(), 0, 0, ts_out));
        EXPECT_EQ(in, out);
        EXPECT_FALSE(c.decompress(ctx, bytes.data(), 0, 3, ts_out)) << "a mode RAW does not have";
        if (r.lines > 1) {  // (0 lines in a header means "full size")
            EXPECT_FALSE(c.decompress(ctx, bytes.data(), r.lines - 1, 0, ts_out)) << "fewer lines than the tile";
        }
    }
    EXPECT_NE(make_codec("raw"), nullptr);
    EXPECT_EQ(make_codec("no_such_codec"), nullptr);
}

TEST(DepthTestCore, MatchesAPlainPerSampleLoop) {
    TileGeometry g;
    g.width = 64; g.height = 64; g.spp = 4;
    SamplePattern pat(4, 9);
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> U(-1.2f, 1.2f), Z(0.1f, 0.9f);
    for (int f = 0; f < 8; ++f) {
        for (int n = 0; n < 40; ++n) {
            ClipTriangle t;
            for (int i = 0; i < 3; ++i) t.open[i] = t.close[i] = glm::vec4(U(rng), U(rng), Z(rng), 1.0f);
            RenderState st{CullMode::None, CompareFunc(f), (n % 3) != 0};
            t.flags = st.flags();
            TriangleSetup s;
            if (setup_triangle(t, g, DepthFormat::Unorm24, s) != SetupResult::Ok) continue;
            TileCoverage cov;
            for (int ty = 0; ty < g.tiles_y(); ++ty)
                for (int tx = 0; tx < g.tiles_x(); ++tx) {
                    if (!rasterize_tile(s, pat, g, DepthFormat::Unorm24, tx, ty, cov)) continue;
                    std::vector<uint32_t> words(256), plain(256);
                    for (auto& w : words) w = rng() & 0xffffff;
                    plain = words;
                    DepthTestResult r = depth_test_tile(s, cov, pat, g, DepthFormat::Unorm24, false, words.data());
                    int tested = 0, passed = 0;
                    for (int i = 0; i < 256; ++i) {
                        if (!cov.mask.test(i)) continue;
                        int px = tx * 8 + (i / 4) % 8, py = ty * 8 + (i / 4) / 8;
                        uint32_t w = sample_depth_word(s.plane, pat, DepthFormat::Unorm24, px, py, i % 4);
                        ++tested;
                        if (depth_compare(st.compare, w, plain[i])) {
                            ++passed;
                            if (st.depth_write) plain[i] = w;
                        }
                    }
                    ASSERT_EQ(words, plain) << compare_name(st.compare);
                    EXPECT_EQ(r.tested, tested);
                    EXPECT_EQ(r.passed, passed);
                }
        }
    }
}

TEST(Hash, Fnv1a64KnownValues) {
    Fnv1a64 h;
    EXPECT_EQ(h.hex(), "fnv1a64:cbf29ce484222325");  // offset basis: empty input
    h.update("a", 1);
    EXPECT_EQ(h.hex(), "fnv1a64:af63dc4c8601ec8c");  // published FNV-1a test vector
}

#include "rtl_models/bit_io.h"

namespace stochz {
namespace {

// bit_io (the one bit packer every codec uses) against a plain
// one-bit-at-a-time model of the documented order (bit k of the stream is
// bit k % 8 of byte k / 8), on buffers of 1 to 80 bytes.
TEST(BitIo, MatchesABitByBitModelAndReportsOverrun) {
    std::mt19937 rng(5);
    for (int trial = 0; trial < 2000; ++trial) {
        const uint32_t bytes = 1 + rng() % 80, cap = bytes * 8;
        std::vector<uint8_t> buf(bytes, 0xee), model(bytes, 0);
        BitWriter w(buf.data(), bytes);
        std::vector<std::pair<uint32_t, uint32_t>> fields;
        uint64_t pos = 0;
        for (;;) {
            uint32_t bits = rng() % 33, v = rng();
            if (!w.put(v, bits)) {
                EXPECT_GT(pos + bits, cap);
                EXPECT_EQ(w.bits_written(), pos) << "a put that does not fit writes nothing";
                break;
            }
            for (uint32_t i = 0; i < bits; ++i, ++pos)
                if ((v >> i) & 1u) model[pos / 8] |= uint8_t(1u << (pos % 8));
            fields.push_back({bits == 32 ? v : v & ((1u << bits) - 1u), bits});
        }
        EXPECT_EQ(buf, model);
        BitReader r(buf.data(), bytes);
        for (auto& f : fields) EXPECT_EQ(r.get(f.second), f.first);
        EXPECT_FALSE(r.overrun());
        {
            BitReader z(buf.data(), bytes);  // the writer zeroes what it did not write
            for (uint64_t k = 0; k < pos; k += 32) z.get(uint32_t(std::min<uint64_t>(32, pos - k)));
            EXPECT_TRUE(z.rest_is_zero());
            EXPECT_FALSE(z.overrun());
        }
        if (pos < cap) {  // a set padding bit is seen
            std::vector<uint8_t> dirty = buf;
            dirty[bytes - 1] |= 0x80;
            BitReader d(dirty.data(), bytes);
            for (auto& f : fields) d.get(f.second);
            EXPECT_FALSE(d.rest_is_zero());
        }
        r.get(uint32_t(cap - r.bits_read()) + 1);
        EXPECT_TRUE(r.overrun());
        EXPECT_EQ(r.bits_read(), cap);
        EXPECT_EQ(r.get(5), 0u) << "reads past the end return 0";
    }
}

}  // namespace
}  // namespace stochz
