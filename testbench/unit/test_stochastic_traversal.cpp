// The bounded stochastic traversal (raster.traversal=hull) against two
// independent checks:
//  - brute force: every sample of the frame tested plainly here, in long
//    double, from the clip-space record (inside the three edges at its own
//    t, u, v, facing allowed, 0 <= z <= w): no sample it covers (clear of
//    ties) may be missing from what the hull traversal emits;
//  - the brute traversal (raster.traversal=brute, today's test on every
//    sample of the bounding box): every tile's mask, count and [zmin, zmax]
//    identical.
// The triangles are the hard cases: near-plane crossings during the shutter,
// edge-on instants, focus-plane crossings, zero CoC, motion of hundreds of
// pixels, slivers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "rtl_models/raster_core.h"
#include "rtl_models/sample_table.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {

TileGeometry make_geo(int w, int h, int spp, int tw = 8, int th = 8, int n = 0, TileSplit split = TileSplit::Time) {
    TileGeometry g;
    g.width = w; g.height = h; g.spp = spp; g.tile_w = tw; g.tile_h = th;
    g.tile_samples = n;
    g.split = split;
    return g;
}

// Plain reference coverage at one sample: +1 covered, 0 not, -1 too close to
// call (an edge, D or a clip plane within a relative 1e-9 of zero).
int reference_cover(const ClipTriangle& tri, const DepthGlobals& g, int W, int H, long double X, long double Y,
                    long double t, long double u, long double v, CullMode cull) {
    const long double xi = -(long double)g.lens_y / (0.5L * H);
    long double P[3][3], z[3];
    long double scale = 0;
    for (int k = 0; k < 3; ++k) {
        long double c[4];
        for (int i = 0; i < 4; ++i) c[i] = (long double)tri.open[k][i] + t * ((long double)tri.close[k][i] - tri.open[k][i]);
        const long double coc = (long double)tri.coc_open[k] + t * ((long double)tri.coc_close[k] - tri.coc_open[k]);
        const long double cx = c[0] + coc * u, cy = c[1] + coc * xi * v, w = c[3];
        P[k][0] = (cx + w) * 0.5L * W;  // pixel-homogeneous, as the contract's viewport
        P[k][1] = (w - cy) * 0.5L * H;
        P[k][2] = w;
        z[k] = c[2];
        for (int i = 0; i < 3; ++i) scale = std::max(scale, std::fabs(P[k][i]));
    }
    auto cross = [](const long double* a, const long double* b, long double* o) {
        o[0] = a[1] * b[2] - a[2] * b[1];
        o[1] = a[2] * b[0] - a[0] * b[2];
        o[2] = a[0] * b[1] - a[1] * b[0];
    };
    long double n[3][3];
    for (int k = 0; k < 3; ++k) cross(P[(k + 1) % 3], P[(k + 2) % 3], n[k]);
    const long double D = P[0][0] * n[0][0] + P[0][1] * n[0][1] + P[0][2] * n[0][2];
    const long double tol_d = 1e-9L * 6 * scale * scale * scale;
    if (std::fabs(D) <= tol_d) return -1;
    const bool front = D < 0;  // the viewport flips y: front facing when D < 0
    if (cull == CullMode::Back && !front) return 0;
    if (cull == CullMode::Front && front) return 0;
    const long double sg = D > 0 ? 1 : -1;
    const long double Xmax = std::max<long double>({std::fabs(X), std::fabs(Y), 1.0L});
    bool close = false;
    long double b[3];
    for (int k = 0; k < 3; ++k) {
        const long double e = sg * (n[k][0] * X + n[k][1] * Y + n[k][2]);
        if (std::fabs(e) <= 1e-9L * 6 * scale * scale * Xmax) close = true;
        else if (e < 0) return 0;
        b[k] = e / (sg * D);
    }
    if (close) return -1;
    // Perspective-correct barycentrics: clip z and w at the sample.
    long double zz = 0, ww = 0;
    for (int k = 0; k < 3; ++k) {
        zz += b[k] * z[k];
        ww += b[k] * P[k][2];
    }
    const long double d = zz / ww;
    if (std::fabs(d) < 1e-4L || std::fabs(d - 1) < 1e-4L) return -1;  // the fp32 descriptor decides the clip there
    return d > 0 && d < 1 ? 1 : 0;
}

struct Frame {
    TileGeometry geo;
    SamplePattern pat;
    DepthGlobals g;
    Frame(const TileGeometry& geo_, uint64_t seed, const DepthGlobals& g_) : geo(geo_), pat(geo_.spp, seed), g(g_) {
        geo.init_groups(pat);
    }
};

struct Outcome {
    uint64_t reference_covered = 0, checked = 0, tested_hull = 0, tested_brute = 0;
};

// Both traversals over every tile of the frame, the plain reference over
// every sample.
void check_triangle(const Frame& f, const ClipTriangle& tri, Outcome& o, const char* what) {
    const TileGeometry& geo = f.geo;
    TriangleSetup sb, sh;
    SampleTables tables(f.pat, geo);
    const SetupResult rb = setup_triangle(tri, geo, DepthFormat::Unorm24, sb, &f.g, false);
    const SetupResult rh = setup_triangle(tri, geo, DepthFormat::Unorm24, sh, &f.g, false, &tables);
    ASSERT_EQ(int(rb), int(rh)) << what;
    std::vector<uint8_t> hull_cov(size_t(geo.width) * geo.height * geo.spp, 0);
    if (rh == SetupResult::Ok) {
        ASSERT_EQ(sb.px0, sh.px0); ASSERT_EQ(sb.px1, sh.px1);
        ASSERT_EQ(sb.py0, sh.py0); ASSERT_EQ(sb.py1, sh.py1);
        TileCoverage cb, ch;
        for (int g = 0; g < geo.groups(); ++g)
            for (int ty = sb.py0 / geo.tile_h; ty <= sb.py1 / geo.tile_h; ++ty)
                for (int tx = sb.px0 / geo.tile_w; tx <= sb.px1 / geo.tile_w; ++tx) {
                    const bool hb = rasterize_tile(sb, f.pat, geo, DepthFormat::Unorm24, tx, ty, cb, g);
                    const bool hh = rasterize_tile(sh, f.pat, geo, DepthFormat::Unorm24, tx, ty, ch, g);
                    o.tested_brute += uint64_t(cb.tested);
                    o.tested_hull += uint64_t(ch.tested);
                    ASSERT_EQ(hb, hh) << what << " tile " << tx << "," << ty << "," << g;
                    if (!hb) continue;
                    ASSERT_EQ(cb.covered, ch.covered) << what << " tile " << tx << "," << ty;
                    ASSERT_EQ(cb.full, ch.full) << what;
                    ASSERT_EQ(cb.zmin_key, ch.zmin_key) << what;
                    ASSERT_EQ(cb.zmax_key, ch.zmax_key) << what;
                    for (int w = 0; w < (geo.samples_per_tile() + 63) / 64; ++w)
                        ASSERT_EQ(cb.mask.w[w], ch.mask.w[w]) << what << " tile " << tx << "," << ty << " word " << w;
                    for (int k = 0; k < geo.samples_per_tile(); ++k) {
                        if (!ch.mask.test(k)) continue;
                        const int pix = k / geo.n(), slot = k % geo.n();
                        const int px = tx * geo.tile_w + pix % geo.tile_w, py = ty * geo.tile_h + pix / geo.tile_w;
                        hull_cov[(size_t(py) * geo.width + px) * geo.spp + geo.member(g, slot)] = 1;
                    }
                }
    }
    const CullMode cull = RenderState::from_flags(tri.flags).cull;
    for (int py = 0; py < geo.height; ++py)
        for (int px = 0; px < geo.width; ++px)
            for (int i = 0; i < geo.spp; ++i) {
                const SampleTUV q = f.pat.tuv(px, py, i);
                const long double X = px + f.pat.sub_x(i) / 256.0L, Y = py + f.pat.sub_y(i) / 256.0L;
                const int r = reference_cover(tri, f.g, geo.width, geo.height, X, Y, q.t, q.u, q.v, cull);
                ++o.checked;
                if (r != 1) continue;
                ++o.reference_covered;
                ASSERT_TRUE(hull_cov[(size_t(py) * geo.width + px) * geo.spp + i])
                    << what << ": sample (" << px << ", " << py << ", " << i << ") at t=" << q.t << " u=" << q.u
                    << " v=" << q.v << " is covered but the hull traversal rejected it";
            }
}

glm::vec4 project(const glm::dmat4& P, glm::dvec3 v) { return glm::vec4(P * glm::dvec4(v, 1.0)); }

}  // namespace

TEST(SampleTables, HoldPatternValuesSortedByTimeCell) {
    for (int spp : {1, 4, 16})
        for (int n : {0, 4})
            for (TileSplit split : {TileSplit::Time, TileSplit::Lens}) {
                if (n && (n >= spp)) continue;
                TileGeometry geo = make_geo(37, 21, spp, 8, 4, n, split);
                SamplePattern pat(spp, 11);
                geo.init_groups(pat);
                SampleTables tables(pat, geo, 1);  // a tiny budget: fewer slots than tiles
                for (int pass = 0; pass < 2; ++pass)
                for (int g = 0; g < geo.groups(); ++g)
                    for (int ty = 0; ty < geo.tiles_y(); ++ty)
                        for (int tx = 0; tx < geo.tiles_x(); ++tx) {
                            const TileSampleTable& ts = tables.tile(tx, ty, g);
                            ASSERT_EQ(ts.n, geo.samples_per_tile());
                            ASSERT_EQ(ts.start[0], 0);
                            ASSERT_EQ(ts.start[TileSampleTable::kTimeCells], ts.n);
                            std::vector<int> seen(size_t(ts.n), 0);
                            for (int c = 0; c < TileSampleTable::kTimeCells; ++c)
                                for (int j = ts.start[c]; j < ts.start[c + 1]; ++j) {
                                    ASSERT_EQ(TileSampleTable::time_cell(ts.t[j]), c);
                                    const int k = ts.idx[j];
                                    ASSERT_EQ(ts.pos[k], j);
                                    ++seen[size_t(k)];
                                    const int pix = k / geo.n(), slot = k % geo.n();
                                    const int lx = pix % geo.tile_w, ly = pix / geo.tile_w;
                                    const int i = geo.member(g, slot);
                                    const SampleTUV q = pat.tuv(tx * geo.tile_w + lx, ty * geo.tile_h + ly, i);
                                    ASSERT_EQ(ts.t[j], q.t);
                                    ASSERT_EQ(ts.u[j], q.u);
                                    ASSERT_EQ(ts.v[j], q.v);
                                    ASSERT_EQ(ts.x[j], float(lx) + pat.sub_x(i) / 256.0f);
                                    ASSERT_EQ(ts.y[j], float(ly) + pat.sub_y(i) / 256.0f);
                                    const SampleTUV r = tables.tuv(tx * geo.tile_w + lx, ty * geo.tile_h + ly, i);
                                    ASSERT_EQ(r.t, q.t);
                                    ASSERT_EQ(r.u, q.u);
                                    ASSERT_EQ(r.v, q.v);
                                }
                            for (int s : seen) ASSERT_EQ(s, 1);
                        }
                // The second pass found tiles evicted and rebuilt them, with the same values.
                EXPECT_GT(tables.builds(), uint64_t(geo.tile_count()));
            }
}

// Random moving and defocused triangles of every hard kind; about ten
// million samples checked against the plain reference.
TEST(HullTraversal, ConservativeAndEqualToBruteOnHardTriangles) {
    const int W = 48, H = 32;
    const double near = 0.5, far = 50.0;
    const glm::dmat4 proj = make_perspective_d3d(0.9, double(W) / H, near, far);
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> U(-1, 1);
    Outcome total;
    int made = 0, ok_setups = 0;
    for (int spp : {4, 16}) {
        for (int kind = 0; kind < 8; ++kind) {
            // Lens: focus at distance F; aperture R (view units). kind 3 has none.
            const double R = kind == 3 ? 0.0 : 0.08, F = 3.0 + 2.0 * U(rng);
            const double c0 = -proj[0][0] * R, c1 = proj[0][0] * R / F;
            const DepthGlobals g = make_depth_globals(proj, c0, c1, proj[1][1] / proj[0][0], W, H, DepthFormat::Unorm24);
            const int n_split = (kind % 2) ? spp / 4 : 0;
            const TileGeometry geo = make_geo(W, H, spp, 8, 8, n_split == spp ? 0 : n_split,
                                              (kind % 4 == 1) ? TileSplit::Lens : TileSplit::Time);
            Frame f(geo, uint64_t(kind * 31 + spp), g);
            for (int it = 0; it < 40; ++it, ++made) {
                ClipTriangle t;
                glm::dvec3 c(U(rng) * 1.5, U(rng) * 1.0, -3.0 - 2.0 * std::abs(U(rng)));
                const double size = kind == 5 ? 0.05 : 0.6;
                glm::dvec3 p0[3], p1[3];
                for (int k = 0; k < 3; ++k) p0[k] = c + glm::dvec3(U(rng), U(rng), U(rng)) * size;
                if (kind == 6) {  // sliver: the third vertex near the first edge
                    p0[2] = 0.5 * (p0[0] + p0[1]) + glm::dvec3(U(rng), U(rng), 0) * 0.004;
                }
                glm::dvec3 move(U(rng) * 2.0, U(rng) * 1.5, U(rng) * 1.0);
                if (kind == 4) move *= 4.0;  // hundreds of pixels
                for (int k = 0; k < 3; ++k) p1[k] = p0[k] + move + glm::dvec3(U(rng), U(rng), U(rng)) * 0.3;
                if (kind == 0) {  // crosses the near plane during the shutter
                    for (int k = 0; k < 3; ++k) p1[k].z = -near * (0.2 + 1.5 * std::abs(U(rng)));
                    if (it % 3 == 0) p0[0].z = 0.3;  // and one vertex behind the eye at open
                }
                if (kind == 2) {  // edge-on instant: rotate through the view direction
                    const glm::dvec3 ctr = (p0[0] + p0[1] + p0[2]) / 3.0;
                    for (int k = 0; k < 3; ++k) {
                        glm::dvec3 d = p0[k] - ctr;
                        p0[k] = ctr + glm::dvec3(d.x * 0.8, d.y, d.x * 0.6 + d.z * 0.1);
                        p1[k] = ctr + move * 0.2 + glm::dvec3(-d.x * 0.8, d.y, d.x * 0.6 - d.z * 0.1);
                    }
                }
                if (kind == 7) {  // focus-plane crossing: vertices on both sides of F, still
                    for (int k = 0; k < 3; ++k) {
                        p0[k].z = -F + (k - 1) * 1.2;
                        p1[k] = p0[k];
                    }
                }
                const bool still = kind == 7;
                for (int k = 0; k < 3; ++k) {
                    t.open[k] = project(proj, p0[k]);
                    t.close[k] = still ? t.open[k] : project(proj, p1[k]);
                    t.coc_open[k] = float(c0 + c1 * t.open[k].w);
                    t.coc_close[k] = float(c0 + c1 * t.close[k].w);
                }
                if (kind == 1 && it % 2) {  // defocus alone
                    for (int k = 0; k < 3; ++k) {
                        t.close[k] = t.open[k];
                        t.coc_close[k] = t.coc_open[k];
                    }
                }
                RenderState rs;
                rs.cull = it % 3 == 0 ? CullMode::Back : it % 3 == 1 ? CullMode::None : CullMode::Front;
                t.flags = rs.flags();
                if (t.is_static()) continue;
                ++ok_setups;
                check_triangle(f, t, total, ("kind " + std::to_string(kind) + " spp " + std::to_string(spp) +
                                             " #" + std::to_string(it)).c_str());
                if (HasFatalFailure()) return;
            }
        }
    }
    std::printf("hull traversal: %d triangles, %llu samples checked, %llu covered by the reference; "
                "coverage tests brute %llu, hull %llu\n", ok_setups, (unsigned long long)total.checked,
                (unsigned long long)total.reference_covered, (unsigned long long)total.tested_brute,
                (unsigned long long)total.tested_hull);
    EXPECT_GT(total.checked, 5000000u);
    EXPECT_GT(total.reference_covered, 20000u);  // the triangles did cover something
    EXPECT_LT(total.tested_hull, total.tested_brute);
}
