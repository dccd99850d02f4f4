// Block testbench of DepthUnit (tlm/depth_unit.h): tile driver -> DepthUnit,
// with the depth cache and the tile-table cache on a MemoryBus -> Memory
// behind it (the memory initialised as after a fast clear, depth tiles filled
// with garbage that a cleared tile must never read).
//   after the run and a flush, memory holds what a plain per-sample loop over
//     the triangles computes; touched tiles lose their clear bit, untouched
//     tiles keep it and their memory is never written
//   line traffic (lines read / written / written without read, first touches)
//     equals what the line policy gives on the plain loop's state
//   timing: tiles on the same screen tile never overlap (interlock); tiles on
//     different screen tiles overlap when tiles_in_flight > 1 and memory is
//     slow, and do not with tiles_in_flight = 1; timing does not change data
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <memory>
#include <set>
#include <vector>

#include "rtl_models/tile_table.h"
#include "testbench/blocks/tb_util.h"
#include "tlm/cache_block.h"
#include "rtl_models/bit_io.h"
#include "rtl_models/depth_test_core.h"
#include "tlm/codec_unit.h"
#include "tlm/depth_unit.h"
#include "tlm/memory.h"
#include "tlm/system.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

constexpr uint8_t kGarbage = 0xAB;

Config depth_cfg() {
    Config c;
    c.raster.tile_width = 4;
    c.raster.tile_height = 4;
    c.scene.spp = 4;  // 64 samples = 4 lines a tile
    c.depth.format = DepthFormat::Unorm24;
    c.timing.mode = "lt";
    return c;
}

TileGeometry depth_geo(const Config& c) {
    return make_tile_geometry(c, 16, 16);  // 4 x 4 screen tiles (x sample groups)
}

struct DepthLane : sc_module {
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    PipeInitiatorSocket<TileTxn> drive{"drive"};
    DepthUnit du;
    CacheBlock depth_cache, tt_cache;
    MemoryBus bus;
    Memory mem;
    FeedbackSink fb{"fb"};
    DepthLane(sc_module_name n, const Config& cfg, sc_time latency)
        : sc_module(n), geo(depth_geo(cfg)), map(geo), pattern(int(cfg.scene.spp), cfg.scene.seed),
          du("depth_unit", cfg, map, pattern, geo),
          depth_cache("depth_cache", cfg.cache.depth, cfg.timing.clock_mhz, cfg.timed()),
          tt_cache("tt_cache", cfg.cache.tile_table, cfg.timing.clock_mhz, cfg.timed()),
          bus("bus", map, 64, cfg.memory.bytes_per_cycle, cfg.memory.clock_mhz, cfg.timed()),
          mem("mem", map.end, latency) {
        drive.bind(du.tiles_in);
        du.feedback_out.bind(fb.in);
        du.to_depth_cache.bind(depth_cache.target);
        du.to_tile_table.bind(tt_cache.target);
        depth_cache.to_memory.bind(bus.clients);
        tt_cache.to_memory.bind(bus.clients);
        bus.to_memory.bind(mem.target);
        // After a fast clear: every header has its clear bit; depth memory is garbage.
        std::memset(mem.data(), kGarbage, map.hiz_base);
        const uint32_t h = TileHeader{}.pack();
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(mem.data() + map.header_addr(i), &h, 4);
    }
    uint32_t header(uint64_t tile) const {
        uint32_t w;
        std::memcpy(&w, mem.data() + map.header_addr(tile), 4);
        return w;
    }
    uint32_t word(uint64_t tile, int idx) const {
        uint32_t w;
        std::memcpy(&w, mem.data() + map.tile_addr(tile) + uint64_t(idx) * 4, 4);
        return w;
    }
};

RenderState state(CompareFunc f, bool write = true) {
    RenderState s;
    s.cull = CullMode::None;
    s.compare = f;
    s.depth_write = write;
    return s;
}

// Triangles over a 16x16 frame; together they leave tile (3, 0) untouched.
std::vector<ClipTriangle> scene_triangles() {
    return {
        // Most of the frame (x + y <= 0.8 in NDC), sloped in depth.
        ndc_triangle({-1.2f, -1.2f, 0.5f}, {2.0f, -1.2f, 0.6f}, {-1.2f, 2.0f, 0.4f}, state(CompareFunc::Less)),
        // Crosses the first in depth: some samples pass, some fail.
        ndc_triangle({-0.5f, -0.8f, 0.3f}, {0.9f, -0.2f, 0.7f}, {-0.1f, 0.9f, 0.45f}, state(CompareFunc::Less)),
        // In front, top left, LessEqual.
        ndc_triangle({-1.0f, 0.2f, 0.2f}, {0.3f, 1.0f, 0.25f}, {-1.0f, 1.0f, 0.2f}, state(CompareFunc::LessEqual)),
        // Passes but does not write.
        ndc_triangle({-0.6f, -0.6f, 0.05f}, {0.6f, -0.6f, 0.05f}, {0.0f, 0.6f, 0.05f}, state(CompareFunc::Less, false)),
        // Greater: only where it is behind what is stored.
        ndc_triangle({-1.0f, -1.0f, 0.55f}, {0.2f, -1.0f, 0.55f}, {-1.0f, 0.1f, 0.55f}, state(CompareFunc::Greater)),
        // Same place as the first, a little in front: every sample passes (Pass decisions).
        ndc_triangle({-1.2f, -1.2f, 0.35f}, {2.0f, -1.2f, 0.45f}, {-1.2f, 2.0f, 0.25f}, state(CompareFunc::Less)),
    };
}

// The tile stream of the triangles (rasterize_tile), with stable storage,
// and the plain per-sample reference.
struct Workload {
    TileGeometry geo;
    DepthFormat fmt;
    std::deque<TriangleSetup> setups;
    std::deque<TileCoverage> covs;
    std::vector<TileTxn> txn;
    // Reference results.
    std::vector<std::vector<uint32_t>> buf;  // [tile][sample in tile order]
    std::set<uint32_t> touched;
    uint64_t lines_read = 0, lines_written = 0, write_only = 0, first_touch = 0;
    uint64_t tested = 0, passed = 0, written = 0, pass_decisions = 0;
    uint64_t coverage_mismatch = 0;
};

bool inside(const TriangleSetup& s, int64_t X, int64_t Y) {
    for (int k = 0; k < 3; ++k)
        if (s.a[k] * X + s.b[k] * Y + s.c[k] < 0) return false;
    return true;
}

Workload build_workload(const TileGeometry& geo, const SamplePattern& pat, DepthFormat fmt,
                        const std::vector<ClipTriangle>& tris, bool use_pass) {
    Workload w;
    w.geo = geo;
    w.fmt = fmt;
    const int n = geo.samples_per_tile();
    w.buf.assign(size_t(geo.tile_count()), std::vector<uint32_t>(size_t(n), clear_word(fmt)));
    for (uint32_t id = 0; id < tris.size(); ++id) {
        TriangleSetup s;
        if (setup_triangle(tris[id], geo, fmt, s) != SetupResult::Ok) ADD_FAILURE() << "setup of triangle " << id;
        w.setups.push_back(s);
        const TriangleSetup& S = w.setups.back();
        const int tn = geo.n();
        for (int ty = 0; ty < geo.tiles_y(); ++ty)
            for (int tx = 0; tx < geo.tiles_x(); ++tx)
            for (int grp = 0; grp < geo.groups(); ++grp) {
                const uint32_t ti = uint32_t((grp * geo.tiles_y() + ty) * geo.tiles_x() + tx);
                // Plain per-sample pass over this screen tile.
                std::vector<bool> cov(size_t(n), false), pass(size_t(n), false);
                int covered = 0;
                bool all_pass = true;
                for (int ly = 0; ly < geo.tile_h; ++ly)
                    for (int lx = 0; lx < geo.tile_w; ++lx)
                        for (int j = 0; j < tn; ++j) {
                            const int i = geo.member(grp, j);  // sample index in the pixel
                            int px = tx * geo.tile_w + lx, py = ty * geo.tile_h + ly;
                            if (px >= geo.width || py >= geo.height) continue;
                            int64_t X = int64_t(px) * kSubpixelScale + pat.sub_x(i);
                            int64_t Y = int64_t(py) * kSubpixelScale + pat.sub_y(i);
                            if (!inside(S, X, Y)) continue;
                            int idx = (ly * geo.tile_w + lx) * tn + j;
                            cov[size_t(idx)] = true;
                            ++covered;
                            float x = float(px) + float(pat.sub_x(i)) / 256.0f;
                            float y = float(py) + float(pat.sub_y(i)) / 256.0f;
                            uint32_t z = encode_depth(fmt, S.plane.eval(x, y));
                            pass[size_t(idx)] = depth_compare(S.state.compare, depth_key(fmt, z),
                                                              depth_key(fmt, w.buf[ti][size_t(idx)]));
                            all_pass = all_pass && pass[size_t(idx)];
                        }
                TileCoverage c;
                bool emitted = rasterize_tile(S, pat, geo, fmt, tx, ty, c, grp);
                if (emitted != (covered > 0)) ++w.coverage_mismatch;
                if (!covered) continue;
                for (int i = 0; i < n; ++i) w.coverage_mismatch += c.mask.test(i) != cov[size_t(i)];
                // Decision: Pass where HiZ could prove it (every covered sample passes).
                TileTxn t;
                t.tile_index = ti;
                t.triangle_id = id;
                t.decision = (use_pass && all_pass && S.state.compare == CompareFunc::Less)
                                 ? CoarseDecision::Pass : CoarseDecision::Ambiguous;
                w.pass_decisions += t.decision == CoarseDecision::Pass;
                const bool skip = t.decision == CoarseDecision::Pass;
                // Line policy on the reference state.
                const bool first = !w.touched.count(ti);
                w.first_touch += first;
                std::vector<bool> line_written(size_t(n / 16), false);
                for (int idx = 0; idx < n; ++idx) {
                    if (!cov[size_t(idx)]) continue;
                    ++w.tested;
                    if (!pass[size_t(idx)]) continue;
                    ++w.passed;
                    if (!S.state.depth_write) continue;
                    ++w.written;
                    const int smp = geo.member(grp, idx % tn);
                    float x = float(tx * geo.tile_w + (idx / tn) % geo.tile_w) + float(pat.sub_x(smp)) / 256.0f;
                    float y = float(ty * geo.tile_h + (idx / tn) / geo.tile_w) + float(pat.sub_y(smp)) / 256.0f;
                    w.buf[ti][size_t(idx)] = encode_depth(fmt, S.plane.eval(x, y));
                    line_written[size_t(idx / 16)] = true;
                }
                for (int l = 0; l < n / 16; ++l) {
                    int cnt = 0;
                    for (int j = 0; j < 16; ++j) cnt += cov[size_t(l * 16 + j)];
                    if (first) {
                        ++w.lines_written;  // leaving the cleared state writes every line
                        continue;
                    }
                    bool need_read = cnt > 0 && !(skip && S.state.depth_write && cnt == 16);
                    w.lines_read += need_read;
                    w.lines_written += line_written[size_t(l)];
                    w.write_only += line_written[size_t(l)] && !need_read;
                }
                w.touched.insert(ti);
                w.covs.push_back(c);
                t.setup = &S;
                t.cov = &w.covs.back();
                w.txn.push_back(t);
            }
    }
    return w;
}

// Sends the tiles like a rasterizer (one a cycle, never before the previous
// was accepted), then flushes both caches.
template <class Lane>
void drive_and_flush(Lane& l, Workload& w) {
    sc_time t = sc_time_stamp();
    for (auto& txn : w.txn) {
        t += ns(1);
        TileTxn x = txn;
        sc_time d = t - sc_time_stamp();
        l.drive.send(x, d);
        t = max_t(t, sc_time_stamp() + d);
    }
    sc_time end = max_t(t, l.du.last_retire());
    l.depth_cache.flush(end);
    l.tt_cache.flush(end);
}

// Runs the tile stream and the flush; false if the driver did not finish.
template <class Lane>
bool run_and_flush(Lane& lane, Workload& w) {
    auto run = std::make_unique<Runner>("runner", [&] { drive_and_flush(lane, w); });
    sc_start();
    return run->finished;
}

// Memory, stats and bus traffic against the plain reference.
void check_memory(const DepthLane& l, const Workload& w, bool finished) {
    ASSERT_TRUE(finished);
    const DepthLane* lane = &l;

    const TileGeometry& g = lane->geo;
    const uint32_t not_clear = TileHeader{false, kCodecModeRaw, 0}.pack();
    for (uint32_t ti = 0; ti < uint32_t(g.tile_count()); ++ti) {
        SCOPED_TRACE("tile " + std::to_string(ti));
        if (w.touched.count(ti)) {
            EXPECT_EQ(lane->header(ti), not_clear);
            int bad = 0;
            for (int idx = 0; idx < g.samples_per_tile(); ++idx) {
                if (lane->word(ti, idx) != w.buf[ti][size_t(idx)] && bad++ < 4)
                    ADD_FAILURE() << "sample " << idx << ": memory " << std::hex << lane->word(ti, idx)
                                  << ", expected " << w.buf[ti][size_t(idx)];
            }
            EXPECT_EQ(bad, 0);
        } else {
            EXPECT_EQ(lane->header(ti), TileHeader{}.pack()) << "untouched tile lost its clear bit";
            for (uint64_t b = 0; b < lane->map.tile_bytes; ++b)
                ASSERT_EQ(lane->mem.data()[lane->map.tile_addr(ti) + b], kGarbage) << "byte " << b;
        }
    }
    nlohmann::json st;
    lane->du.report(st);
    EXPECT_EQ(st["ztest.tiles"], w.txn.size());
    EXPECT_EQ(st["ztest.samples_tested"], w.tested);
    EXPECT_EQ(st["ztest.samples_passed"], w.passed);
    EXPECT_EQ(st["ztest.samples_written"], w.written);
    EXPECT_EQ(st["ztest.lines_read"], w.lines_read);
    EXPECT_EQ(st["ztest.lines_written"], w.lines_written);
    EXPECT_EQ(st["ztest.lines_written_without_read"], w.write_only);
    EXPECT_EQ(st["ztest.tiles_first_touch_after_clear"], w.first_touch);
    EXPECT_EQ(st["ztest.header_reads"], w.txn.size());
    EXPECT_EQ(st["ztest.header_writes"], w.touched.size());
    // The depth cache holds the whole frame: first touches allocate by
    // full-line writes, so memory never sees a depth read; the flush writes
    // every line of every touched tile. The headers fill at most two lines.
    EXPECT_EQ(lane->bus.bytes(Stream::Depth, false), 0u);
    EXPECT_EQ(lane->bus.bytes(Stream::Depth, true), w.touched.size() * lane->map.tile_bytes);
    const uint64_t header_lines = (uint64_t(g.tile_count()) * 4 + 63) / 64;
    EXPECT_EQ(lane->bus.bytes(Stream::TileTable, false), header_lines * 64);
    EXPECT_EQ(lane->bus.bytes(Stream::TileTable, true), header_lines * 64);
    EXPECT_TRUE(lane->fb.got.empty());
}

}  // namespace

TEST(DepthUnitTb, MemoryMatchesPlainPerSampleLoop) {
    Config cfg = depth_cfg();
    auto lane = std::make_unique<DepthLane>("lane", cfg, ns(80));
    Workload w = build_workload(lane->geo, lane->pattern, cfg.depth.format, scene_triangles(), true);
    ASSERT_EQ(w.coverage_mismatch, 0u) << "driver: rasterize_tile disagrees with the edge functions";
    ASSERT_GT(w.pass_decisions, 0u);
    ASSERT_GT(w.write_only, 0u);          // the write-without-read path is exercised
    ASSERT_LT(w.passed, w.tested);        // some samples fail
    ASSERT_EQ(w.touched.count(3), 0u);    // tile (3, 0) is never drawn
    check_memory(*lane, w, run_and_flush(*lane, w));
}

TEST(DepthUnitTb, SampleGroupTilesMatchPlainPerSampleLoop) {
    // 4x4 pixels x 2 of the 4 samples (lens halves): 2 lines a tile, 32 tiles.
    Config cfg = depth_cfg();
    cfg.raster.tile_samples = 2;
    cfg.raster.tile_split = "lens";
    auto lane = std::make_unique<DepthLane>("lane", cfg, ns(80));
    ASSERT_EQ(lane->geo.tile_count(), 32);
    ASSERT_EQ(lane->map.tile_bytes, 128u);
    Workload w = build_workload(lane->geo, lane->pattern, cfg.depth.format, scene_triangles(), true);
    ASSERT_EQ(w.coverage_mismatch, 0u) << "driver: rasterize_tile disagrees with the edge functions";
    ASSERT_GT(w.pass_decisions, 0u);
    ASSERT_EQ(w.touched.count(3), 0u);
    ASSERT_EQ(w.touched.count(16 + 3), 0u);
    check_memory(*lane, w, run_and_flush(*lane, w));
}


TEST(DepthUnitTb, InterlockSameTileOverlapDifferentTiles) {
    Config many = depth_cfg();
    many.ztest.tiles_in_flight = 4;
    Config one = depth_cfg();
    one.ztest.tiles_in_flight = 1;
    const sc_time latency = ns(200);
    auto a = std::make_unique<DepthLane>("many", many, latency);
    auto b = std::make_unique<DepthLane>("one", one, latency);
    auto c = std::make_unique<DepthLane>("pair", many, latency);
    // Two full-frame-ish triangles: every screen tile is visited twice.
    std::vector<ClipTriangle> tris = {scene_triangles()[0], scene_triangles()[1], scene_triangles()[5]};
    Workload wa = build_workload(a->geo, a->pattern, many.depth.format, tris, false);
    Workload wb = build_workload(b->geo, b->pattern, one.depth.format, tris, false);
    // Back to back on one screen tile, then a neighbour: small triangles
    // inside tile 5 (pixels 4..7 x 4..7) and tile 6.
    std::vector<ClipTriangle> small = {
        ndc_triangle({-0.45f, 0.05f, 0.5f}, {-0.05f, 0.05f, 0.5f}, {-0.25f, 0.45f, 0.5f}, state(CompareFunc::Less)),
        ndc_triangle({-0.45f, 0.05f, 0.4f}, {-0.05f, 0.05f, 0.4f}, {-0.25f, 0.45f, 0.4f}, state(CompareFunc::Less)),
        ndc_triangle({0.05f, 0.05f, 0.5f}, {0.45f, 0.05f, 0.5f}, {0.25f, 0.45f, 0.5f}, state(CompareFunc::Less)),
    };
    Workload wc = build_workload(c->geo, c->pattern, many.depth.format, small, false);
    ASSERT_EQ(wc.txn.size(), 3u);
    ASSERT_EQ(wc.txn[0].tile_index, 5u);
    ASSERT_EQ(wc.txn[1].tile_index, 5u);
    ASSERT_EQ(wc.txn[2].tile_index, 6u);
    std::vector<DepthUnit::TileTiming> ta, tb_, tc;
    a->du.record_timing(&ta);
    b->du.record_timing(&tb_);
    c->du.record_timing(&tc);
    auto run = std::make_unique<Runner>("runner", [&] {
        drive_and_flush(*a, wa);
        drive_and_flush(*b, wb);
        drive_and_flush(*c, wc);
    });
    sc_start();
    ASSERT_TRUE(run->finished);
    ASSERT_EQ(ta.size(), wa.txn.size());
    ASSERT_EQ(tb_.size(), wb.txn.size());

    for (const auto* log : {&ta, &tb_}) {
        int same_tile_pairs = 0;
        for (size_t i = 0; i < log->size(); ++i) {
            EXPECT_GT((*log)[i].done, (*log)[i].issue);
            for (size_t j = i + 1; j < log->size(); ++j) {
                if ((*log)[j].tile_index != (*log)[i].tile_index) continue;
                ++same_tile_pairs;
                EXPECT_GE((*log)[j].issue, (*log)[i].done)
                    << "tile " << (*log)[i].tile_index << ": triangle " << (*log)[j].triangle_id
                    << " issued at " << str((*log)[j].issue) << " before triangle " << (*log)[i].triangle_id
                    << " was done at " << str((*log)[i].done);
            }
        }
        EXPECT_GT(same_tile_pairs, 10);
    }
    // tiles_in_flight = 4: consecutive tiles on different screen tiles overlap.
    int overlaps = 0;
    for (size_t i = 0; i + 1 < ta.size(); ++i)
        if (ta[i].tile_index != ta[i + 1].tile_index && ta[i + 1].issue < ta[i].done) ++overlaps;
    EXPECT_GT(overlaps, int(ta.size()) / 2);
    EXPECT_LT(ta[1].issue, ta[0].done) << "first two tiles (screen tiles " << ta[0].tile_index << ", "
                                        << ta[1].tile_index << ") did not overlap";
    // tiles_in_flight = 1: strictly one after the other.
    for (size_t i = 0; i + 1 < tb_.size(); ++i) EXPECT_GE(tb_[i + 1].issue, tb_[i].done) << i;
    // The back-to-back pair: the second waits exactly for the first (the
    // interlock, counted as a stall); the neighbour tile does not wait.
    ASSERT_EQ(tc.size(), 3u);
    EXPECT_EQ(tc[1].issue, tc[0].done) << str(tc[1].issue) << " vs " << str(tc[0].done);
    EXPECT_EQ(c->du.interlock_stalls(), 1u);
    EXPECT_LT(tc[2].issue, tc[1].done);
    EXPECT_LT(tc[2].issue, tc[0].done + ns(5));
    for (uint32_t ti : wc.touched)
        for (int idx = 0; idx < c->geo.samples_per_tile(); ++idx)
            ASSERT_EQ(c->word(ti, idx), wc.buf[ti][size_t(idx)]) << "tile " << ti << " sample " << idx;
    // Overlap shortens the frame; timing never changes the data.
    EXPECT_LT(a->du.last_retire(), b->du.last_retire());
    EXPECT_EQ(0, std::memcmp(a->mem.data(), b->mem.data(), a->map.end));
    for (uint32_t ti : wa.touched)
        for (int idx = 0; idx < a->geo.samples_per_tile(); ++idx)
            ASSERT_EQ(a->word(ti, idx), wa.buf[ti][size_t(idx)]) << "tile " << ti << " sample " << idx;
}

// ---- pre-cache codec: DepthUnit -> CodecUnit -> depth cache (Paper I §3) ----

namespace {

// A codec whose decisions a test can predict: the non-cleared words of a
// 64-sample tile span less than 2^20 -> 3 lines (lowest word, clear mask,
// 20-bit offsets); otherwise no mode fits.
class RangeCodec : public TileCodec {
public:
    static bool fits(const uint32_t* w, uint32_t n, uint32_t clear, uint32_t& lo) {
        lo = UINT32_MAX;
        uint32_t hi = 0;
        for (uint32_t i = 0; i < n; ++i)
            if (w[i] != clear) { lo = std::min(lo, w[i]); hi = std::max(hi, w[i]); }
        if (lo == UINT32_MAX) lo = hi = 0;
        return hi - lo < (1u << 20);
    }
    const char* name() const override { return "range"; }
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override {
        uint32_t lo;
        if (ctx.n != 64 || !fits(in.words, ctx.n, ctx.clear_word, lo)) return {};
        BitWriter bw(out, 3 * kLineBytes);
        bw.put(lo, 32);
        for (uint32_t i = 0; i < 64; ++i) bw.put(in.words[i] == ctx.clear_word, 1);
        for (uint32_t i = 0; i < 64; ++i) bw.put(in.words[i] == ctx.clear_word ? 0 : in.words[i] - lo, 20);
        return {true, 3, 3};
    }
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode, TileSamples& out) override {
        if (mode != 3 || lines != 3 || ctx.n != 64) return false;
        BitReader br(in, 3 * kLineBytes);
        const uint32_t lo = br.get(32);
        uint64_t clear = 0;
        for (uint32_t i = 0; i < 64; ++i) clear |= uint64_t(br.get(1)) << i;
        for (uint32_t i = 0; i < 64; ++i) {
            const uint32_t r = br.get(20);
            out.words[i] = (clear >> i) & 1 ? ctx.clear_word : lo + r;
        }
        return !br.overrun();
    }
};

struct PreLane : sc_module {
    Config cfg;
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    PipeInitiatorSocket<TileTxn> drive{"drive"};
    DepthUnit du;
    CodecUnit codec;
    CacheBlock depth_cache, tt_cache;
    MemoryBus bus;
    Memory mem;
    FeedbackSink fb{"fb"};
    PreLane(sc_module_name n, const Config& c)
        : sc_module(n), cfg(c), geo(depth_geo(c)), map(geo), pattern(int(c.scene.spp), c.scene.seed),
          du("depth_unit", cfg, map, pattern, geo),
          codec("codec", cfg, map, pattern, geo, &globals, std::make_unique<RangeCodec>()),
          depth_cache("depth_cache", cfg.cache.depth, cfg.timing.clock_mhz, cfg.timed()),
          tt_cache("tt_cache", cfg.cache.tile_table, cfg.timing.clock_mhz, cfg.timed()),
          bus("bus", map, 64, cfg.memory.bytes_per_cycle, cfg.memory.clock_mhz, cfg.timed()),
          mem("mem", map.end, ns(80)) {
        drive.bind(du.tiles_in);
        du.feedback_out.bind(fb.in);
        du.to_depth_cache.bind(depth_cache.target);
        du.to_tile_table.bind(tt_cache.target);
        codec.to_memory.bind(depth_cache.target);
        codec.to_tile_table.bind(tt_cache.target);
        depth_cache.to_memory.bind(bus.clients);
        tt_cache.to_memory.bind(bus.clients);
        bus.to_memory.bind(mem.target);
        codec.attach_depth_cache(&depth_cache);
        du.attach_codec(&codec);
        std::memset(mem.data(), kGarbage, map.hiz_base);
        const uint32_t h = TileHeader{}.pack();
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(mem.data() + map.header_addr(i), &h, 4);
    }
    TileHeader header(uint64_t tile) const {
        uint32_t w;
        std::memcpy(&w, mem.data() + map.header_addr(tile), 4);
        return TileHeader::unpack(w);
    }
};

}  // namespace

TEST(DepthUnitTb, PreCacheCodecRecompressesOnlyWhatPaperISays) {
    Config cfg = depth_cfg();
    cfg.codec.name = "range";
    cfg.codec.placement = "pre";
    cfg.cache.depth.size_kb = 1;  // 16 lines: tiles get evicted and re-read
    auto lane = std::make_unique<PreLane>("pre", cfg);
    Workload w = build_workload(lane->geo, lane->pattern, cfg.depth.format, scene_triangles(), true);
    ASSERT_EQ(w.coverage_mismatch, 0u);

    // The policy, replayed tile by tile on a plain copy of the buffer:
    // cleared or compressed tiles that get a write are compressed again; a
    // RAW tile only when the triangle overwrites every sample; every access
    // to a compressed tile decompresses it.
    enum State { Clear, Compressed, Raw };
    const uint32_t n = 64, clearw = clear_word(cfg.depth.format);
    std::vector<State> st(size_t(lane->geo.tile_count()), Clear);
    std::vector<std::vector<uint32_t>> buf(st.size(), std::vector<uint32_t>(n, clearw));
    uint64_t compresses = 0, decompresses = 0, raw_partial = 0, raw_overwritten = 0, recompressed = 0, failed = 0;
    for (const TileTxn& t : w.txn) {
        std::vector<uint32_t>& b = buf[t.tile_index];
        State& s = st[t.tile_index];
        decompresses += s == Compressed;
        DepthTestResult r = depth_test_tile(*t.setup, *t.cov, lane->pattern, lane->geo, cfg.depth.format,
                                            t.decision == CoarseDecision::Pass, b.data());
        if (!r.written) continue;
        if (s == Raw && uint32_t(r.written) < n) { ++raw_partial; continue; }
        raw_overwritten += s == Raw;
        recompressed += s == Compressed;
        ++compresses;
        uint32_t lo;
        s = RangeCodec::fits(b.data(), n, clearw, lo) ? Compressed : Raw;
        failed += s == Raw;
    }
    ASSERT_GT(raw_partial, 0u) << "workload never updates a RAW tile in part";
    ASSERT_GT(recompressed, 0u);
    ASSERT_GT(failed, 0u);
    ASSERT_GT(compresses - failed, 0u);

    ASSERT_TRUE(run_and_flush(*lane, w));
    nlohmann::json s;
    lane->codec.report(s);
    lane->du.report(s);
    EXPECT_EQ(s["codec.compress_calls"], compresses);
    EXPECT_EQ(s["codec.compress_failures"], failed);
    EXPECT_EQ(s["codec.recompressions"], recompressed);
    EXPECT_EQ(s["codec.decompress_calls"], decompresses);
    EXPECT_EQ(s["ztest.raw_tiles_updated_per_line"], raw_partial);
    EXPECT_EQ(s["ztest.raw_tiles_overwritten"], raw_overwritten);
    // Memory after the flush: the header says how, and the tile decodes to the plain loop's buffer.
    std::vector<uint32_t> words(n);
    for (uint32_t ti = 0; ti < uint32_t(st.size()); ++ti) {
        SCOPED_TRACE("tile " + std::to_string(ti));
        const TileHeader h = lane->header(ti);
        switch (st[ti]) {
            case Clear: EXPECT_TRUE(h.clear); continue;
            case Compressed: EXPECT_EQ(h, (TileHeader{false, 3, 3})); break;
            case Raw: EXPECT_EQ(h, (TileHeader{false, 0, 0})); break;
        }
        ASSERT_TRUE(lane->codec.decode(ti, h, lane->mem.data() + lane->map.tile_addr(ti), words.data()));
        EXPECT_EQ(words, w.buf[ti]);
        EXPECT_EQ(words, buf[ti]);
    }
}
