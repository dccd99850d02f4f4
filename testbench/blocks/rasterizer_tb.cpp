// Block testbench of Rasterizer (tlm/rasterizer.h): triangle driver ->
// Rasterizer -> TileSink (coverage copied: the module reuses its buffer).
//   the union of each triangle's tile masks equals a brute-force per-sample
//     test written here (own viewport snap to the 1/256 grid, own edge
//     functions, D3D top-left rule); no sample twice, nothing off screen;
//     edges through sample points and shared edges cover each sample once
//   tile bookkeeping: index / tile_x / tile_y, covered count, full flag, the
//     [zmin, zmax] keys bound every covered sample, back-face culling
//   timing: emission times increase; with an idle rasterizer each tile leaves
//     at arrival + setup + the coverage-test cycles of the bounding-box part
//     of every tile visited so far (samples_per_cycle a cycle)
//   back-pressure: a slow consumer delays later tiles and the triangle input
//   moving triangles (the 5D path): the tiles cover exactly the samples a
//     double-precision inside test at each sample's time finds (samples within
//     1e-6 px of an edge skipped); the descriptor kind is counted
//   w x h x n tiles (n < spp, split by time stratum or lens cell): each group
//     tile holds only its members, tile index (g * tiles_y + ty) * tiles_x + tx,
//     the groups together cover exactly the brute-force samples
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "rtl_models/depth_function.h"
#include "rtl_models/scene.h"
#include "testbench/blocks/tb_util.h"
#include "tlm/rasterizer.h"
#include "tlm/system.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

Config raster_cfg() {
    Config c;
    c.raster.tile_width = 4;
    c.raster.tile_height = 4;
    c.scene.spp = 4;  // 64 samples a tile
    c.raster.samples_per_cycle = 16;
    c.raster.setup_cycles = 3;
    c.raster.fifo_depth = 2;
    c.timing.clock_mhz = 500.0;  // 2 ns cycles
    c.depth.format = DepthFormat::Float32;
    return c;
}

TileGeometry raster_geo(const Config& c) {
    return make_tile_geometry(c, 37, 23);  // partial tiles on the right and at the bottom
}

struct RasterBench : sc_module {
    TileGeometry geo;
    SamplePattern pattern;
    PipeInitiatorSocket<TriangleTxn> drive{"drive"};
    Rasterizer raster;
    TileSink sink{"sink"};
    std::function<void(RasterBench&)> body;
    bool finished = false;
    SC_HAS_PROCESS(RasterBench);
    RasterBench(sc_module_name n, const Config& cfg, std::function<void(RasterBench&)> b,
                const DepthGlobals& globals = DepthGlobals{})
        : sc_module(n), geo(raster_geo(cfg)), pattern(int(cfg.scene.spp), cfg.scene.seed),
          raster("rasterizer", cfg, pattern, geo, globals), body(std::move(b)) {
        drive.bind(raster.triangles_in);
        raster.tiles_out.bind(sink.in);
        SC_THREAD(run);
    }
    void run() {
        body(*this);
        finished = true;
    }
};

// NDC of a screen position (pixels, y down) on a W x H frame.
glm::vec3 at_px(double sx, double sy, double z, const TileGeometry& g) {
    return glm::vec3(float(2.0 * sx / g.width - 1.0), float(1.0 - 2.0 * sy / g.height), float(z));
}

RenderState st(CullMode c = CullMode::None) {
    RenderState s;
    s.cull = c;
    return s;
}

// The test triangles: random ones (both windings, partly off screen), a quad
// split on its diagonal, a rectangle whose edges run through sample points
// split in two, a back face, a sub-pixel sliver, one with w != 1.
std::vector<ClipTriangle> test_triangles(const TileGeometry& g, const SamplePattern& pat) {
    std::vector<ClipTriangle> t;
    uint64_t seed = 99;
    auto uniform = [&](double lo, double hi) {  // splitmix64
        uint64_t z = (seed += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return lo + (hi - lo) * double(z >> 11) / 9007199254740992.0;
    };
    for (int k = 0; k < 6; ++k) {
        glm::vec3 v[3];
        for (auto& p : v) p = glm::vec3(float(uniform(-1.3, 1.3)), float(uniform(-1.3, 1.3)), float(uniform(0.1, 0.9)));
        t.push_back(ndc_triangle(v[0], v[1], v[2], st()));
    }
    // Quad on its diagonal (shared edge).
    glm::vec3 q0 = at_px(3.3, 2.1, 0.5, g), q1 = at_px(30.7, 4.9, 0.6, g), q2 = at_px(27.2, 20.6, 0.4, g),
              q3 = at_px(5.5, 17.3, 0.3, g);
    t.push_back(ndc_triangle(q0, q1, q2, st()));
    t.push_back(ndc_triangle(q0, q2, q3, st()));
    // Rectangle with its left and top edges on sample 0's column and row and
    // its right and bottom edges on sample 1's: the fill rule decides.
    const double x0 = 6 + pat.sub_x(0) / 256.0, y0 = 5 + pat.sub_y(0) / 256.0;
    const double x1 = 21 + pat.sub_x(1) / 256.0, y1 = 14 + pat.sub_y(1) / 256.0;
    t.push_back(ndc_triangle(at_px(x0, y0, 0.2, g), at_px(x1, y0, 0.2, g), at_px(x0, y1, 0.2, g), st()));
    t.push_back(ndc_triangle(at_px(x1, y0, 0.2, g), at_px(x1, y1, 0.2, g), at_px(x0, y1, 0.2, g), st()));
    // Back face (clockwise in NDC, y up), culled.
    t.push_back(ndc_triangle(at_px(2, 2, 0.5, g), at_px(30, 2, 0.5, g), at_px(2, 20, 0.5, g), st(CullMode::Back)));
    // Sub-pixel sliver.
    t.push_back(ndc_triangle(at_px(10.1, 10.1, 0.5, g), at_px(10.3, 10.15, 0.5, g), at_px(10.2, 10.4, 0.5, g), st()));
    // w = 2: the same screen triangle as the first quad half, scaled.
    ClipTriangle w2 = ndc_triangle(q0, q1, q2, st());
    for (auto& p : w2.open) p *= 2.0f;
    for (int i = 0; i < 3; ++i) w2.close[i] = w2.open[i];
    t.push_back(w2);
    return t;
}

// Brute-force reference of one triangle: covered samples (frame index
// (py * W + px) * spp + i) and the bounding box the tile walk visits.
struct RefTri {
    bool emits = false;
    int px0 = 0, py0 = 0, px1 = -1, py1 = -1;
    std::vector<uint8_t> cover;
};

int64_t floor_div256(int64_t v) { return v >= 0 ? v / 256 : -((-v + 255) / 256); }

RefTri reference(const ClipTriangle& tri, const TileGeometry& g, const SamplePattern& pat) {
    RefTri r;
    r.cover.assign(size_t(g.width) * g.height * g.spp, 0);
    RenderState s = RenderState::from_flags(tri.flags);
    int64_t X[3], Y[3];
    for (int i = 0; i < 3; ++i) {
        double w = tri.open[i].w;
        X[i] = std::llround((double(tri.open[i].x) / w + 1.0) * 0.5 * g.width * 256.0);
        Y[i] = std::llround((1.0 - double(tri.open[i].y) / w) * 0.5 * g.height * 256.0);
    }
    // Facing: sign of det[(x, y, w)_0, (x, y, w)_1, (x, y, w)_2] (> 0 front).
    const glm::dvec3 a(tri.open[0].x, tri.open[0].y, tri.open[0].w), b(tri.open[1].x, tri.open[1].y, tri.open[1].w),
        c(tri.open[2].x, tri.open[2].y, tri.open[2].w);
    const double det = a.x * (b.y * c.z - b.z * c.y) - a.y * (b.x * c.z - b.z * c.x) + a.z * (b.x * c.y - b.y * c.x);
    if (s.cull == CullMode::Back && det < 0) return r;
    if (s.cull == CullMode::Front && det > 0) return r;
    const int64_t area2 = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
    if (area2 == 0) return r;
    const int64_t sg = area2 > 0 ? 1 : -1;
    r.px0 = int(std::max<int64_t>(0, floor_div256(std::min({X[0], X[1], X[2]}))));
    r.px1 = int(std::min<int64_t>(g.width - 1, floor_div256(std::max({X[0], X[1], X[2]}))));
    r.py0 = int(std::max<int64_t>(0, floor_div256(std::min({Y[0], Y[1], Y[2]}))));
    r.py1 = int(std::min<int64_t>(g.height - 1, floor_div256(std::max({Y[0], Y[1], Y[2]}))));
    for (int py = 0; py < g.height; ++py)
        for (int px = 0; px < g.width; ++px)
            for (int i = 0; i < g.spp; ++i) {
                const int64_t PX = int64_t(px) * 256 + pat.sub_x(i), PY = int64_t(py) * 256 + pat.sub_y(i);
                bool in = true;
                for (int e = 0; e < 3 && in; ++e) {
                    const int p = e, q = (e + 1) % 3;
                    const int64_t E = ((X[q] - X[p]) * (PY - Y[p]) - (Y[q] - Y[p]) * (PX - X[p])) * sg;
                    const int64_t nx = -(Y[q] - Y[p]) * sg, ny = (X[q] - X[p]) * sg;  // inward normal
                    const bool top_left = nx > 0 || (nx == 0 && ny > 0);          // y grows downwards
                    in = E > 0 || (E == 0 && top_left);
                }
                if (in) {
                    r.cover[(size_t(py) * g.width + px) * g.spp + i] = 1;
                    r.emits = true;
                }
            }
    return r;
}

// Tiles the bounding box visits, in row order (and sample group within a
// screen tile), with the coverage-test cost of the part of the box inside
// each, in cycles.
struct Visit { int tx, ty, g; uint64_t cycles; bool interior; };
std::vector<Visit> visits(const RefTri& r, const TileGeometry& g, uint32_t spc) {
    std::vector<Visit> v;
    if (r.px0 > r.px1 || r.py0 > r.py1) return v;
    for (int ty = r.py0 / g.tile_h; ty <= r.py1 / g.tile_h; ++ty)
        for (int tx = r.px0 / g.tile_w; tx <= r.px1 / g.tile_w; ++tx)
            for (int grp = 0; grp < g.groups(); ++grp) {
                int x0 = std::max(r.px0, tx * g.tile_w), x1 = std::min(r.px1, tx * g.tile_w + g.tile_w - 1);
                int y0 = std::max(r.py0, ty * g.tile_h), y1 = std::min(r.py1, ty * g.tile_h + g.tile_h - 1);
                uint64_t tests = uint64_t(x1 - x0 + 1) * uint64_t(y1 - y0 + 1) * uint64_t(g.n());
                v.push_back({tx, ty, grp, (tests + spc - 1) / spc,
                             x1 - x0 + 1 == g.tile_w && y1 - y0 + 1 == g.tile_h});
            }
    return v;
}

// Which samples of a pixel a group tile holds, from the pattern's strata:
// group g of n samples = the samples whose time stratum (or lens cell) / n == g.
std::vector<int> expected_members(const TileGeometry& g, const SamplePattern& pat, int grp) {
    std::vector<int> m;
    for (int s = 0; s < g.spp; ++s) {
        int key = g.split == TileSplit::Lens ? pat.lens_cell(s) : pat.time_stratum(s);
        if (g.groups() == 1 || key / g.n() == grp) m.push_back(s);
    }
    return m;
}

}  // namespace

namespace {

void coverage_and_timing(const Config& cfg) {
    const sc_time cycle = ns(2), spacing = ns(5000);
    std::vector<ClipTriangle> tris;
    std::vector<sc_time> tri_accept;
    auto b = std::make_unique<RasterBench>("bench", cfg, [&](RasterBench& s) {
        for (size_t k = 0; k < tris.size(); ++k) {
            TriangleTxn txn;
            txn.tri = tris[k];
            txn.id = uint32_t(k);
            sc_time d = spacing * double(k + 1) - sc_time_stamp();  // the rasterizer is idle each time
            s.drive.send(txn, d);
            tri_accept.push_back(sc_time_stamp() + d);
        }
    });
    tris = test_triangles(b->geo, b->pattern);
    sc_start();
    ASSERT_TRUE(b->finished);
    const TileGeometry& g = b->geo;
    const int n = g.samples_per_tile();
    const int tn = g.n();
    ASSERT_EQ(g.groups() * tn, g.spp);
    for (int grp = 0; grp < g.groups(); ++grp) {
        std::vector<int> m = expected_members(g, b->pattern, grp), got_m;
        for (int j = 0; j < tn; ++j) got_m.push_back(g.member(grp, j));
        std::sort(got_m.begin(), got_m.end());
        EXPECT_EQ(got_m, m) << "members of group " << grp;
    }

    std::map<uint32_t, std::vector<const TileRecord*>> by_tri;
    for (const auto& r : b->sink.got) by_tri[r.txn.triangle_id].push_back(&r);
    for (size_t k = 1; k < b->sink.got.size(); ++k)
        EXPECT_GT(b->sink.got[k].arrival, b->sink.got[k - 1].arrival) << "tile " << k;

    std::vector<uint8_t> quad(size_t(g.width) * g.height * g.spp, 0), rect(quad.size(), 0);
    uint64_t emitting = 0;
    for (uint32_t id = 0; id < tris.size(); ++id) {
        SCOPED_TRACE("triangle " + std::to_string(id));
        EXPECT_EQ(tri_accept[id], spacing * double(id + 1));
        const RefTri ref = reference(tris[id], g, b->pattern);
        emitting += ref.emits;
        std::vector<uint8_t> got(ref.cover.size(), 0);
        const auto& tiles = by_tri[id];
        uint32_t prev_index = 0;
        for (size_t j = 0; j < tiles.size(); ++j) {
            const TileRecord& r = *tiles[j];
            const TileCoverage& c = r.cov;
            EXPECT_EQ(r.txn.tile_index, uint32_t((c.group * g.tiles_y() + c.tile_y) * g.tiles_x() + c.tile_x));
            const uint32_t order = uint32_t((c.tile_y * g.tiles_x() + c.tile_x) * g.groups() + c.group);
            if (j) {
                EXPECT_GT(order, prev_index) << "tiles not in row order";
            }
            prev_index = order;
            EXPECT_EQ(r.setup.state.compare, RenderState::from_flags(tris[id].flags).compare);
            int covered = 0;
            uint32_t lo = UINT32_MAX, hi = 0;
            for (int i = 0; i < n; ++i) {
                if (!c.mask.test(i)) continue;
                ++covered;
                const int pix = i / tn, s = g.member(c.group, i % tn);
                const int px = c.tile_x * g.tile_w + pix % g.tile_w, py = c.tile_y * g.tile_h + pix / g.tile_w;
                ASSERT_LT(px, g.width) << "coverage off screen";
                ASSERT_LT(py, g.height) << "coverage off screen";
                uint8_t& cell = got[(size_t(py) * g.width + px) * g.spp + s];
                EXPECT_EQ(cell, 0) << "sample covered twice";
                cell = 1;
                const uint32_t key =
                    depth_key(cfg.depth.format, sample_depth_word(r.setup.plane, b->pattern, cfg.depth.format, px, py, s));
                lo = std::min(lo, key);
                hi = std::max(hi, key);
            }
            EXPECT_GT(covered, 0) << "empty tile emitted";
            EXPECT_EQ(c.covered, covered);
            EXPECT_EQ(c.full, covered == n);
            EXPECT_LE(c.zmin_key, lo);
            EXPECT_GE(c.zmax_key, hi);
        }
        int diff = 0;
        for (size_t i = 0; i < got.size(); ++i)
            if (got[i] != ref.cover[i] && diff++ < 5)
                ADD_FAILURE() << "sample " << i % g.spp << " of pixel (" << (i / g.spp) % g.width << ", "
                              << (i / g.spp) / g.width << "): rasterizer " << int(got[i]) << ", reference "
                              << int(ref.cover[i]);
        EXPECT_EQ(diff, 0);
        if (id == 6 || id == 7)
            for (size_t i = 0; i < got.size(); ++i) quad[i] += got[i];
        if (id == 8 || id == 9)
            for (size_t i = 0; i < got.size(); ++i) rect[i] += got[i];

        // Timing: idle at arrival; setup, then each visited tile's test cycles.
        sc_time t = spacing * double(id + 1) + cycle * double(cfg.raster.setup_cycles);
        const sc_time start = t;
        size_t j = 0;
        uint64_t interior = 0;
        for (const Visit& v : visits(ref, g, cfg.raster.samples_per_cycle)) {
            t += cycle * double(v.cycles);
            bool any = false;
            for (int py = v.ty * g.tile_h; py < std::min(g.height, (v.ty + 1) * g.tile_h); ++py)
                for (int px = v.tx * g.tile_w; px < std::min(g.width, (v.tx + 1) * g.tile_w); ++px)
                    for (int s : expected_members(g, b->pattern, v.g))
                        any = any || ref.cover[(size_t(py) * g.width + px) * g.spp + s];
            if (!any) continue;
            interior += v.interior;
            ASSERT_LT(j, tiles.size()) << "missing tile (" << v.tx << ", " << v.ty << ")";
            EXPECT_EQ(tiles[j]->txn.tile_index, uint32_t((v.g * g.tiles_y() + v.ty) * g.tiles_x() + v.tx));
            EXPECT_EQ(tiles[j]->arrival, t) << "tile (" << v.tx << ", " << v.ty << ") left at "
                                            << str(tiles[j]->arrival) << ", expected " << str(t);
            ++j;
        }
        EXPECT_EQ(j, tiles.size());
        if (!tiles.empty()) {
            // At least tile-size / samples_per_cycle cycles per tile whose
            // whole area lies in the bounding box.
            const double per_tile = double(n) / cfg.raster.samples_per_cycle;
            EXPECT_GE(tiles.back()->arrival - start, cycle * (per_tile * double(interior)));
            EXPECT_GT(tiles.back()->arrival, start);
        }
    }
    EXPECT_GE(emitting, 10u);
    EXPECT_TRUE(by_tri[10].empty()) << "the back face was not culled";
    // Shared edges: the quad's and the rectangle's samples are covered exactly
    // once by the two halves (the rectangle's count is known in closed form).
    for (auto v : quad) EXPECT_LE(v, 1);
    for (auto v : rect) EXPECT_LE(v, 1);
    uint64_t rect_samples = 0;
    for (auto v : rect) rect_samples += v;
    const double x0 = 6 + b->pattern.sub_x(0) / 256.0, y0 = 5 + b->pattern.sub_y(0) / 256.0;
    const double x1 = 21 + b->pattern.sub_x(1) / 256.0, y1 = 14 + b->pattern.sub_y(1) / 256.0;
    uint64_t expect_rect = 0;  // half-open [x0, x1) x [y0, y1): top and left edges in, bottom and right out
    for (int py = 0; py < g.height; ++py)
        for (int px = 0; px < g.width; ++px)
            for (int s = 0; s < g.spp; ++s) {
                double x = px + b->pattern.sub_x(s) / 256.0, y = py + b->pattern.sub_y(s) / 256.0;
                expect_rect += x >= x0 && x < x1 && y >= y0 && y < y1;
            }
    EXPECT_EQ(rect_samples, expect_rect);
    nlohmann::json stj;
    b->raster.report(stj);
    EXPECT_EQ(stj["raster.triangles_in"], tris.size());
    EXPECT_EQ(stj["raster.triangles_backface_culled"], 1);
    EXPECT_EQ(stj["raster.tiles_out"], b->sink.got.size());
}

}  // namespace

TEST(RasterizerTb, CoverageMatchesBruteForceAndTimingModel) { coverage_and_timing(raster_cfg()); }

TEST(RasterizerTb, TimeSplitTilesOfTwoSamples) {
    Config cfg = raster_cfg();
    cfg.raster.tile_samples = 2;
    cfg.raster.tile_split = "time";
    coverage_and_timing(cfg);
}

TEST(RasterizerTb, LensSplitTilesOfTwoSamples) {
    Config cfg = raster_cfg();
    cfg.raster.tile_samples = 2;
    cfg.raster.tile_split = "lens";
    coverage_and_timing(cfg);
}

TEST(RasterizerTb, OneSampleTilesOfEightSpp) {
    Config cfg = raster_cfg();
    cfg.scene.spp = 8;
    cfg.raster.tile_samples = 1;
    cfg.raster.tile_split = "lens";
    cfg.raster.samples_per_cycle = 4;
    coverage_and_timing(cfg);
}

TEST(RasterizerTb, SlowConsumerDelaysTilesAndTriangles) {
    const Config cfg = raster_cfg();
    const sc_time cycle = ns(2), P = ns(40);
    const size_t F = cfg.raster.fifo_depth;
    std::vector<ClipTriangle> tris;
    std::vector<sc_time> tri_accept;
    auto b = std::make_unique<RasterBench>("bench", cfg, [&](RasterBench& s) {
        sc_time t = sc_time_stamp();
        for (size_t k = 0; k < tris.size(); ++k) {
            TriangleTxn txn;
            txn.tri = tris[k];
            txn.id = uint32_t(k);
            sc_time d = t - sc_time_stamp();
            s.drive.send(txn, d);
            t = sc_time_stamp() + d;  // next one as soon as this one is accepted
            tri_accept.push_back(t);
        }
    });
    b->sink.accept_at = min_interval(P);
    {
        // Only triangles that emit tiles: the quad halves and the rectangle halves, twice.
        auto all = test_triangles(b->geo, b->pattern);
        for (int rep = 0; rep < 2; ++rep)
            for (int k : {6, 7, 8, 9}) tris.push_back(all[size_t(k)]);
    }
    sc_start();
    ASSERT_TRUE(b->finished);
    const auto& got = b->sink.got;
    ASSERT_GT(got.size(), 20u);
    std::map<uint32_t, sc_time> last_accept, first_arrival;
    for (size_t k = 0; k < got.size(); ++k) {
        const uint32_t id = got[k].txn.triangle_id;
        if (!first_arrival.count(id)) first_arrival[id] = got[k].arrival;
        last_accept[id] = got[k].accepted;
        if (!k) continue;
        // The next tile's tests start only once the previous tile was taken.
        sc_time min_gap = got[k - 1].txn.triangle_id == id ? cycle : cycle * double(cfg.raster.setup_cycles + 1);
        EXPECT_GE(got[k].arrival, got[k - 1].accepted + min_gap) << "tile " << k;
        EXPECT_GE(got[k].accepted, got[k - 1].accepted + P);
    }
    ASSERT_EQ(last_accept.size(), tris.size());
    // Triangle k enters the FIFO when triangle k - F starts, after triangle
    // k - F - 1 has handed over its last tile.
    for (size_t k = F + 1; k < tris.size(); ++k)
        EXPECT_GE(tri_accept[k], last_accept[uint32_t(k - F - 1)]) << "triangle " << k;
    EXPECT_GT(tri_accept.back(), P * 10.0);
}

TEST(RasterizerTb, MovingTrianglesCoverTheirSweptSamples) {
    Config cfg = raster_cfg();
    const TileGeometry g0 = raster_geo(cfg);
    const glm::dmat4 proj = make_perspective_d3d(0.9, double(g0.width) / g0.height, 0.5, 20.0);
    const DepthGlobals globals = make_depth_globals(proj, 0.0, 0.0, 1.0, g0.width, g0.height, cfg.depth.format);
    auto clip = [&](glm::dvec3 v) { return glm::vec4(proj * glm::dvec4(v, 1.0)); };
    auto moving = [&](const glm::dvec3 open[3], const glm::dvec3 close[3]) {
        ClipTriangle t;
        for (int k = 0; k < 3; ++k) {
            t.open[k] = clip(open[k]);
            t.close[k] = clip(close[k]);
        }
        t.flags = st().flags();
        return t;
    };
    std::vector<ClipTriangle> tris;
    {
        // Translation: every vertex moves by the same view-space vector.
        const glm::dvec3 o[3] = {{-0.6, -0.4, -3.0}, {0.5, -0.3, -3.0}, {0.0, 0.6, -3.2}};
        glm::dvec3 c[3];
        for (int k = 0; k < 3; ++k) c[k] = o[k] + glm::dvec3(0.5, 0.15, 0.0);
        tris.push_back(moving(o, c));
        // Per-vertex motion, also in depth.
        const glm::dvec3 o2[3] = {{-0.9, 0.2, -2.5}, {0.2, -0.7, -2.5}, {0.4, 0.5, -2.7}};
        const glm::dvec3 c2[3] = {{-0.5, 0.3, -2.6}, {0.1, -0.2, -2.3}, {0.9, 0.6, -2.9}};
        tris.push_back(moving(o2, c2));
    }
    ASSERT_FALSE(tris[0].is_static());
    ASSERT_EQ(choose_depth_function(tris[0], false), DepthFunctionKind::Translation);
    ASSERT_EQ(choose_depth_function(tris[1], false), DepthFunctionKind::VertexMotion);
    auto b = std::make_unique<RasterBench>("bench", cfg, [&](RasterBench& s) {
        for (size_t k = 0; k < tris.size(); ++k) {
            TriangleTxn txn;
            txn.tri = tris[k];
            txn.id = uint32_t(k);
            sc_time d = ns(1000) * double(k + 1) - sc_time_stamp();
            s.drive.send(txn, d);
        }
    }, globals);
    sc_start();
    ASSERT_TRUE(b->finished);
    const TileGeometry& g = b->geo;
    const int n = g.samples_per_tile();
    for (uint32_t id = 0; id < tris.size(); ++id) {
        SCOPED_TRACE("triangle " + std::to_string(id));
        std::vector<uint8_t> got(size_t(g.width) * g.height * g.spp, 0);
        sc_time last;
        int tiles = 0;
        for (const auto& r : b->sink.got) {
            if (r.txn.triangle_id != id) continue;
            ++tiles;
            EXPECT_GT(r.arrival, last);
            last = r.arrival;
            for (int i = 0; i < n; ++i) {
                if (!r.cov.mask.test(i)) continue;
                const int pix = i / g.spp;
                const int px = r.cov.tile_x * g.tile_w + pix % g.tile_w, py = r.cov.tile_y * g.tile_h + pix / g.tile_w;
                ASSERT_LT(px, g.width);
                ASSERT_LT(py, g.height);
                got[(size_t(py) * g.width + px) * g.spp + i % g.spp] += 1;
            }
        }
        EXPECT_GT(tiles, 4);
        // Reference: the triangle at the sample's time, projected, edge-tested in double.
        int covered = 0, skipped = 0, diff = 0;
        for (int py = 0; py < g.height; ++py)
            for (int px = 0; px < g.width; ++px)
                for (int i = 0; i < g.spp; ++i) {
                    const double t = b->pattern.tuv(px, py, i).t;
                    double X[3], Y[3];
                    for (int k = 0; k < 3; ++k) {
                        glm::dvec4 P = glm::dvec4(tris[id].open[k]) +
                                       t * (glm::dvec4(tris[id].close[k]) - glm::dvec4(tris[id].open[k]));
                        X[k] = (P.x / P.w + 1.0) * 0.5 * g.width;
                        Y[k] = (1.0 - P.y / P.w) * 0.5 * g.height;
                    }
                    const double sx = px + b->pattern.sub_x(i) / 256.0, sy = py + b->pattern.sub_y(i) / 256.0;
                    const double area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
                    bool in = true, near_edge = false;
                    for (int e = 0; e < 3; ++e) {
                        const int p = e, q = (e + 1) % 3;
                        const double E = ((X[q] - X[p]) * (sy - Y[p]) - (Y[q] - Y[p]) * (sx - X[p])) * (area > 0 ? 1 : -1);
                        const double len = std::hypot(X[q] - X[p], Y[q] - Y[p]);
                        if (std::abs(E) / len < 1e-6) near_edge = true;
                        in = in && E > 0;
                    }
                    const uint8_t v = got[(size_t(py) * g.width + px) * g.spp + i];
                    EXPECT_LE(v, 1) << "sample covered twice";
                    if (near_edge) {
                        ++skipped;
                        continue;
                    }
                    covered += in;
                    if ((v != 0) != in && diff++ < 5)
                        ADD_FAILURE() << "sample " << i << " of pixel (" << px << ", " << py << ") at t = " << t
                                      << ": rasterizer " << int(v) << ", reference " << in;
                }
        EXPECT_EQ(diff, 0);
        EXPECT_GT(covered, 100);
        EXPECT_LT(skipped, 5);
    }
    nlohmann::json stj;
    b->raster.report(stj);
    EXPECT_EQ(stj[std::string("raster.triangles_by_function.") + depth_function_name(DepthFunctionKind::Translation)], 1);
    EXPECT_EQ(stj[std::string("raster.triangles_by_function.") + depth_function_name(DepthFunctionKind::VertexMotion)], 1);
}
