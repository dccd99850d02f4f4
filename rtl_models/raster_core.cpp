#include "raster_core.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "sample_table.h"

namespace stochz {

// Time bins of the hull traversal move a triangle's vertices by about this
// many pixels (fewer bins cost less setup, finer ones test fewer samples).
constexpr double kHullPixelsPerBin = 2.0;

namespace {
inline int64_t floor_div(int64_t a, int64_t b) {
    int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}
}  // namespace

namespace {

SetupResult setup_stochastic(const ClipTriangle& tri, const TileGeometry& geo, TriangleSetup& s,
                             const DepthGlobals& g, bool defocus6) {
    s.stochastic = true;
    s.globals = &g;
    s.hom = to_homogeneous(tri, geo.width, geo.height);
    s.fn = make_depth_function(choose_depth_function(tri, defocus6), s.hom, g);
    s.reset_blocks();
    for (int i = 0; i < depth_function_coefficients(s.fn.kind); ++i)
        if (!std::isfinite(s.fn.k[i])) return SetupResult::Degenerate;
    s.front_facing = true;  // per sample
    // Screen bounds per 1/16 of the shutter (interval_screen_box): a cheap
    // per-sample reject, and their union is the bounding box. A vertex at
    // w <= 0 at a bucket end: no bound.
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    bool bounded = true;
    for (int b = 0; b < TriangleSetup::kTimeBuckets; ++b) {
        double bx[4];
        if (!interval_screen_box(s.hom, g, double(b) / TriangleSetup::kTimeBuckets,
                                 double(b + 1) / TriangleSetup::kTimeBuckets, bx)) {
            bounded = false;
            bx[0] = bx[1] = -1e30; bx[2] = bx[3] = 1e30;
        }
        // Widen by a pixel so float rounding of the box never rejects a covered sample.
        s.bucket_box[b][0] = float(std::max(bx[0] - 1.0, -1e30));
        s.bucket_box[b][1] = float(std::max(bx[1] - 1.0, -1e30));
        s.bucket_box[b][2] = float(std::min(bx[2] + 1.0, 1e30));
        s.bucket_box[b][3] = float(std::min(bx[3] + 1.0, 1e30));
        x0 = std::min(x0, bx[0]); x1 = std::max(x1, bx[2]);
        y0 = std::min(y0, bx[1]); y1 = std::max(y1, bx[3]);
    }
    if (bounded) {
        if (!(x0 <= x1) || x1 < 0.0 || y1 < 0.0 || x0 >= geo.width || y0 >= geo.height) return SetupResult::OutsideScreen;
        s.px0 = int(std::max(0.0, std::floor(x0)));
        s.px1 = int(std::min(double(geo.width - 1), std::floor(x1)));
        s.py0 = int(std::max(0.0, std::floor(y0)));
        s.py1 = int(std::min(double(geo.height - 1), std::floor(y1)));
    } else {
        s.px0 = 0; s.px1 = geo.width - 1; s.py0 = 0; s.py1 = geo.height - 1;
    }
    if (s.tables) {
        make_time_bins(s.hom, g, TileSampleTable::kTimeCells, kHullPixelsPerBin, s.bounds);
        // |x|, |y|, |w| of any vertex over the shutter and lens (the brute test's magnitudes).
        for (int c = 0; c < 3; ++c) {
            double m = 0;
            for (int k = 0; k < 3; ++k) {
                const double lens = c == 0 ? std::abs(double(g.lens_x)) : c == 1 ? std::abs(double(g.lens_y)) : 0.0;
                m = std::max(m, std::max(std::abs(s.hom.open[k][c]), std::abs(s.hom.close[k][c])) +
                                    lens * std::max(std::abs(s.hom.coc_open[k]), std::abs(s.hom.coc_close[k])));
            }
            s.vertex_bound[c] = m;
        }
    }
    return SetupResult::Ok;
}

// The brute traversal's per-sample reject: outside the screen box of the
// sample's 1/16 of the shutter.
inline bool bucket_reject(const TriangleSetup& s, float X, float Y, float t) {
#ifndef STOCHZ_NO_BUCKET_REJECT  // (a build without it checks that the bounds are conservative)
    const int b = std::min(TriangleSetup::kTimeBuckets - 1, int(t * TriangleSetup::kTimeBuckets));
    const float* bx = s.bucket_box[b];
    return X < bx[0] || X > bx[2] || Y < bx[1] || Y > bx[3];
#else
    (void)s; (void)X; (void)Y; (void)t;
    return false;
#endif
}

// Edge functions and facing of the triangle at (t, u, v), in double from the
// vertices: the reference coverage decision.
bool cover_double(const TriangleSetup& s, double X, double Y, double t, double u, double v) {
    const DepthGlobals& g = *s.globals;
    glm::dvec3 P[3];
    for (int k = 0; k < 3; ++k) {
        P[k] = s.hom.open[k] + t * (s.hom.close[k] - s.hom.open[k]);
        double c = s.hom.coc_open[k] + t * (s.hom.coc_close[k] - s.hom.coc_open[k]);
        P[k].x += c * double(g.lens_x) * u;
        P[k].y += c * double(g.lens_y) * v;
    }
    const double D = glm::dot(P[0], glm::cross(P[1], P[2]));
    if (!(D != 0.0) || !std::isfinite(D)) return false;
    // Pixel-homogeneous determinant has the opposite sign of the clip-space one
    // (the viewport flips y): front facing when D < 0.
    const bool front = D < 0.0;
    if (s.state.cull == CullMode::Back && !front) return false;
    if (s.state.cull == CullMode::Front && front) return false;
    const double sg = D > 0.0 ? 1.0 : -1.0;
    for (int k = 0; k < 3; ++k) {
        glm::dvec3 n = glm::cross(P[(k + 1) % 3], P[(k + 2) % 3]) * sg;
        double e = n.x * X + n.y * Y + n.z;
        // Shared edges give exactly negated e for the two triangles; a tie goes
        // to the triangle whose edge normal points right, or down (top-left).
        if (e < 0.0 || (e == 0.0 && !(n.x > 0.0 || (n.x == 0.0 && n.y > 0.0)))) return false;
    }
    return true;
}

inline bool depth_clip_word(const TriangleSetup& s, DepthFormat fmt, int px, int py, float X, float Y,
                            float t, float u, float v, uint32_t& word) {
    const float val = s.eval_depth(px, py, X, Y, t, u, v);
    if (!(val >= 0.0f && val <= 1.0f)) return false;  // depth clip; also rejects NaN
    word = encode_depth(fmt, val);
    return true;
}

}  // namespace

void TriangleSetup::fill_block(int slot, int bx, int by) const {
    if (globals->origin == DescriptorOrigin::Grid8) {
        blocks_[slot] = fn.rebased(bx, by);
    } else {
        if (!windows_ready_) {
            windows_ = make_depth_windows(hom, *globals);
            windows_ready_ = true;
        }
        blocks_[slot] = make_local_depth_function(fn.kind, hom, *globals,
                                                  local_expansion(fn.kind, hom, *globals, windows_, bx, by));
    }
    block_x_[slot] = bx;
    block_y_[slot] = by;
}

SampleTUV tables_tuv(SampleTables& tables, int px, int py, int i) { return tables.tuv(px, py, i); }

bool stochastic_sample(const TriangleSetup& s, const SamplePattern& pat, DepthFormat fmt, int px, int py, int i,
                       uint32_t& word) {
    const SampleTUV q = pat.tuv(px, py, i);
    const float Xf = float(px) + float(pat.sub_x(i)) * (1.0f / kSubpixelScale);
    const float Yf = float(py) + float(pat.sub_y(i)) * (1.0f / kSubpixelScale);
    if (bucket_reject(s, Xf, Yf, q.t)) return false;
    const double X = double(pat.sub_x(i)) / kSubpixelScale + px, Y = double(pat.sub_y(i)) / kSubpixelScale + py;
    if (!cover_double(s, X, Y, q.t, q.u, q.v)) return false;
    return depth_clip_word(s, fmt, px, py, float(X), float(Y), q.t, q.u, q.v, word);
}

SetupResult setup_triangle(const ClipTriangle& tri, const TileGeometry& geo, DepthFormat fmt,
                           TriangleSetup& s, const DepthGlobals* globals, bool defocus6, SampleTables* tables) {
    s.state = RenderState::from_flags(tri.flags);
    s.draw = tri.draw;
    s.stochastic = false;
    s.tables = tables;
    if (!tri.is_static()) {
        if (!globals) return SetupResult::NotStatic;
        return setup_stochastic(tri, geo, s, *globals, defocus6);
    }

    double X[3], Y[3], v[3];
    int64_t XI[3], YI[3];
    const double W = geo.width, H = geo.height;
    for (int i = 0; i < 3; ++i) {
        const glm::vec4& p = tri.open[i];
        double w = p.w;
        if (!(w > 0.0)) return SetupResult::Degenerate;  // the clipper keeps w > 0
        double sx = (double(p.x) / w + 1.0) * 0.5 * W;
        double sy = (1.0 - double(p.y) / w) * 0.5 * H;
        // The front end's guard band keeps |X|, |Y| below 2^27 subpixels; refuse
        // anything that would overflow the int64 edge functions instead of
        // wrapping (defensive: a record not made by our front end).
        if (!std::isfinite(sx) || !std::isfinite(sy) || std::abs(sx) > 0x1p20 || std::abs(sy) > 0x1p20)
            return SetupResult::Degenerate;
        XI[i] = std::llround(sx * kSubpixelScale);
        YI[i] = std::llround(sy * kSubpixelScale);
        X[i] = double(XI[i]) / kSubpixelScale;
        Y[i] = double(YI[i]) / kSubpixelScale;
        v[i] = is_complementary(fmt) ? (w - double(p.z)) / w : double(p.z) / w;
    }

    // Facing from the clip-space determinant of (x, y, w) (CONTRACT.md).
    auto& p0 = tri.open[0];
    auto& p1 = tri.open[1];
    auto& p2 = tri.open[2];
    glm::dvec3 a0(p0.x, p0.y, p0.w), a1(p1.x, p1.y, p1.w), a2(p2.x, p2.y, p2.w);
    double det = glm::dot(a0, glm::cross(a1, a2));
    s.front_facing = det > 0.0;
    if (det == 0.0) return SetupResult::Degenerate;
    if (s.state.cull == CullMode::Back && !s.front_facing) return SetupResult::Culled;
    if (s.state.cull == CullMode::Front && s.front_facing) return SetupResult::Culled;

    int64_t area2 = (XI[1] - XI[0]) * (YI[2] - YI[0]) - (XI[2] - XI[0]) * (YI[1] - YI[0]);
    if (area2 == 0) return SetupResult::Degenerate;
    const int64_t sg = area2 > 0 ? 1 : -1;
    for (int k = 0; k < 3; ++k) {
        int i = (k + 1) % 3, j = (k + 2) % 3;
        // E = cross(Vj - Vi, P - Vi), positive inside when area2 > 0.
        int64_t a = -(YI[j] - YI[i]) * sg;
        int64_t b = (XI[j] - XI[i]) * sg;
        int64_t c = -(a * XI[i] + b * YI[i]);
        bool top_left = a > 0 || (a == 0 && b > 0);
        if (!top_left) c -= 1;  // E >= 0 becomes E > 0 on right and bottom edges
        s.a[k] = a;
        s.b[k] = b;
        s.c[k] = c;
    }

    int64_t minX = std::min({XI[0], XI[1], XI[2]}), maxX = std::max({XI[0], XI[1], XI[2]});
    int64_t minY = std::min({YI[0], YI[1], YI[2]}), maxY = std::max({YI[0], YI[1], YI[2]});
    int64_t px0 = std::max<int64_t>(0, floor_div(minX, kSubpixelScale));
    int64_t px1 = std::min<int64_t>(geo.width - 1, floor_div(maxX, kSubpixelScale));
    int64_t py0 = std::max<int64_t>(0, floor_div(minY, kSubpixelScale));
    int64_t py1 = std::min<int64_t>(geo.height - 1, floor_div(maxY, kSubpixelScale));
    if (px0 > px1 || py0 > py1) return SetupResult::OutsideScreen;
    s.px0 = int(px0); s.px1 = int(px1); s.py0 = int(py0); s.py1 = int(py1);

    // Reference point: centroid clamped to the screen, on the subpixel grid.
    double cx = std::clamp((X[0] + X[1] + X[2]) / 3.0, 0.0, W);
    double cy = std::clamp((Y[0] + Y[1] + Y[2]) / 3.0, 0.0, H);
    cx = std::round(cx * kSubpixelScale) / kSubpixelScale;
    cy = std::round(cy * kSubpixelScale) / kSubpixelScale;
    s.plane = make_depth_plane(X, Y, v, cx, cy);
    return SetupResult::Ok;
}

void TileGeometry::init_groups(const SamplePattern& pat) {
    const int nn = n();
    if (spp % nn || nn < 1) throw std::invalid_argument("tile samples must divide spp");
    // Rank of each sample by its stratum in the split dimension.
    int order[16];
    for (int s = 0; s < spp; ++s) order[s] = s;
    if (groups() > 1) {
        auto key = [&](int s) { return split == TileSplit::Time ? pat.time_stratum(s) : pat.lens_cell(s); };
        std::sort(order, order + spp, [&](int a, int b) { return key(a) < key(b); });
    }
    for (int i = 0; i < spp; ++i) {
        members[i] = uint8_t(order[i]);
        position[order[i]] = uint8_t(i);
    }
}

namespace {

// The fp32 coverage test of the hull traversal: the vertices re-based to the
// tile's corner (x' = x - X0 w, y' = y - Y0 w: a shear of determinant 1, which
// leaves D and every edge value unchanged and keeps the fp32 terms small),
// and a margin that bounds the fp32 evaluation's error plus the double
// reference's own. Where every value clears its margin the fp32 signs are the
// double test's signs; otherwise the sample goes to the double test.
struct FastCoverage {
    bool ok = false;
    float ox[3] = {}, oy[3] = {}, ow[3] = {}, dx[3] = {}, dy[3] = {}, dw[3] = {}, co[3] = {}, dc[3] = {};
    float lx = 0, ly = 0;
    float margin_e = 0, margin_d = 0;
};

void fast_coverage_setup(const TriangleSetup& s, int X0, int Y0, int tw, int th, FastCoverage& f) {
    const DepthGlobals& g = *s.globals;
    double pm[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
        const glm::dvec3& O = s.hom.open[k];
        const glm::dvec3 D = s.hom.close[k] - s.hom.open[k];
        const double ox = O.x - X0 * O.z, oy = O.y - Y0 * O.z, dx = D.x - X0 * D.z, dy = D.y - Y0 * D.z;
        f.ox[k] = float(ox); f.oy[k] = float(oy); f.ow[k] = float(O.z);
        f.dx[k] = float(dx); f.dy[k] = float(dy); f.dw[k] = float(D.z);
        f.co[k] = float(s.hom.coc_open[k]);
        f.dc[k] = float(s.hom.coc_close[k] - s.hom.coc_open[k]);
        const double cm = std::abs(s.hom.coc_open[k]) + std::abs(s.hom.coc_close[k] - s.hom.coc_open[k]);
        pm[0] = std::max(pm[0], std::abs(ox) + std::abs(dx) + cm * std::abs(double(g.lens_x)));
        pm[1] = std::max(pm[1], std::abs(oy) + std::abs(dy) + cm * std::abs(double(g.lens_y)));
        pm[2] = std::max(pm[2], std::abs(O.z) + std::abs(D.z));
    }
    f.lx = g.lens_x;
    f.ly = g.lens_y;
    // |n| <= 2 |P||P| per component; e = n . (x', y', 1) with |x'| <= tw, |y'| <= th.
    const double se = 2.0 * (pm[1] * pm[2] * tw + pm[0] * pm[2] * th + pm[0] * pm[1]);
    const double sd = 6.0 * pm[0] * pm[1] * pm[2];
    const double* pa = s.vertex_bound;  // the double test's terms, not re-based
    const double xa = double(X0) + tw, ya = double(Y0) + th;
    const double te = 2.0 * (pa[1] * pa[2] * xa + pa[0] * pa[2] * ya + pa[0] * pa[1]);
    const double td = 6.0 * pa[0] * pa[1] * pa[2];
    // About 21 and 29 roundings' worth in fp32 (see docs/PERFORMANCE.md), taken 3x and 2x;
    // the double test's own error (and the double re-basing) generously.
    const double me = 64.0 * 0x1p-24 * se + 256.0 * 0x1p-53 * te;
    const double md = 64.0 * 0x1p-24 * sd + 256.0 * 0x1p-53 * td;
    f.ok = std::isfinite(me) && std::isfinite(md) && me < 1e30 && md < 1e30;
    for (int k = 0; k < 3 && f.ok; ++k)
        f.ok = std::isfinite(f.ox[k]) && std::isfinite(f.oy[k]) && std::isfinite(f.dx[k]) && std::isfinite(f.dy[k]);
    f.margin_e = float(me) * 1.0001f;
    f.margin_d = float(md) * 1.0001f;
}

// 1 covered (edges and facing), 0 not, -1 too close to call in fp32.
inline int fast_cover(const FastCoverage& f, CullMode cull, float xl, float yl, float t, float u, float v) {
    float px[3], py[3], pw[3];
    for (int k = 0; k < 3; ++k) {
        const float c = f.co[k] + t * f.dc[k];
        pw[k] = f.ow[k] + t * f.dw[k];
        px[k] = (f.ox[k] + t * f.dx[k]) + (c * f.lx) * u;
        py[k] = (f.oy[k] + t * f.dy[k]) + (c * f.ly) * v;
    }
    float nx[3], ny[3], nz[3];
    for (int k = 0; k < 3; ++k) {
        const int i = k == 2 ? 0 : k + 1, j = k == 0 ? 2 : k - 1;  // (k + 1) % 3, (k + 2) % 3
        nx[k] = py[i] * pw[j] - pw[i] * py[j];
        ny[k] = pw[i] * px[j] - px[i] * pw[j];
        nz[k] = px[i] * py[j] - py[i] * px[j];
    }
    const float D = px[0] * nx[0] + py[0] * ny[0] + pw[0] * nz[0];
    if (!(std::abs(D) > f.margin_d)) return -1;  // also NaN
    const bool front = D < 0.0f;
    if (cull == CullMode::Back && !front) return 0;
    if (cull == CullMode::Front && front) return 0;
    int sure = 0;
    for (int k = 0; k < 3; ++k) {
        const float raw = nx[k] * xl + ny[k] * yl + nz[k];
        const float e = front ? -raw : raw;  // sg * e: the sign of D orients the edges
        if (e < -f.margin_e) return 0;
        sure += e > f.margin_e;
    }
    return sure == 3 ? 1 : -1;
}

// fast_cover over n samples, branch-free so the loop vectorises: code[i] is
// fast_cover's answer for sample i.
void fast_cover_batch(const FastCoverage& f, CullMode cull, int n, const float* xl, const float* yl, const float* t,
                      const float* u, const float* v, int32_t* code) {
    const bool cull_back = cull == CullMode::Back, cull_front = cull == CullMode::Front;
    for (int q = 0; q < n; ++q) {
        float px[3], py[3], pw[3];
        for (int k = 0; k < 3; ++k) {
            const float c = f.co[k] + t[q] * f.dc[k];
            pw[k] = f.ow[k] + t[q] * f.dw[k];
            px[k] = (f.ox[k] + t[q] * f.dx[k]) + (c * f.lx) * u[q];
            py[k] = (f.oy[k] + t[q] * f.dy[k]) + (c * f.ly) * v[q];
        }
        float nx[3], ny[3], nz[3];
        for (int k = 0; k < 3; ++k) {
            const int i = k == 2 ? 0 : k + 1, j = k == 0 ? 2 : k - 1;
            nx[k] = py[i] * pw[j] - pw[i] * py[j];
            ny[k] = pw[i] * px[j] - px[i] * pw[j];
            nz[k] = px[i] * py[j] - py[i] * px[j];
        }
        const float D = px[0] * nx[0] + py[0] * ny[0] + pw[0] * nz[0];
        const int sure_d = std::abs(D) > f.margin_d;  // false for NaN
        const int front = D < 0.0f;
        const int culled = (cull_back & !front) | (cull_front & front);
        const float sg = front ? -1.0f : 1.0f;
        int out = 0, in = 0;
        for (int k = 0; k < 3; ++k) {
            const float e = sg * (nx[k] * xl[q] + ny[k] * yl[q] + nz[k]);
            out |= e < -f.margin_e;
            in += e > f.margin_e;
        }
        // Undecided D: -1; culled or an edge surely outside: 0; all edges surely inside: 1; else -1.
        const int decided_no = culled | out;
        code[q] = sure_d ? (decided_no ? 0 : (in == 3 ? 1 : -1)) : -1;
    }
}

bool rasterize_tile_hull(const TriangleSetup& s, const TileGeometry& geo, DepthFormat fmt, int tile_x, int tile_y,
                         TileCoverage& out, int group) {
    const int tx0 = tile_x * geo.tile_w, ty0 = tile_y * geo.tile_h;
    const int x0 = std::max(tx0, s.px0), x1 = std::min(tx0 + geo.tile_w - 1, s.px1);
    const int y0 = std::max(ty0, s.py0), y1 = std::min(ty0 + geo.tile_h - 1, s.py1);
    out.tested = out.bound_checks = out.fallbacks = out.covered = 0;
    out.full = false;
    out.has_words = out.words != nullptr;
    if (x0 > x1 || y0 > y1) return false;
    const float fx0 = float(tx0), fy0 = float(ty0), fx1 = float(tx0 + geo.tile_w), fy1 = float(ty0 + geo.tile_h);
    auto misses = [&](const float* bx) { return bx[0] > fx1 || bx[2] < fx0 || bx[1] > fy1 || bx[3] < fy0; };
    // Bins whose box meets the tile, eight at a time first; the table is not
    // even fetched for a tile the triangle's bins all miss.
    uint16_t live[TileSampleTable::kTimeCells];
    int nlive = 0;
    const StochasticBounds& bd = s.bounds;
    for (int gi = 0; gi < int(bd.group_box.size()); ++gi) {
        if (misses(bd.group_box[size_t(gi)].data())) continue;
        const int b1 = std::min(bd.bins, (gi + 1) * StochasticBounds::kGroup);
        for (int b = gi * StochasticBounds::kGroup; b < b1; ++b)
            if (!misses(bd.bin[size_t(b)].box)) live[nlive++] = uint16_t(b);
    }
    if (!nlive) return false;
    const TileSampleTable& ts = s.tables->tile(tile_x, tile_y, group);
    // The triangle's bounding box inside the tile, tile-local: brute tests no sample outside it.
    const float cx0 = float(x0 - tx0), cx1 = float(x1 - tx0 + 1), cy0 = float(y0 - ty0), cy1 = float(y1 - ty0 + 1);
    const int shift = 8 - bd.log2_bins;  // TileSampleTable::kTimeCells = 256 cells a shutter
    FastCoverage fc;
    uint32_t lo = UINT32_MAX, hi = 0;
    int ncand = 0;
    int covered = 0, tested = 0, checks = 0, fallbacks = 0;
    // Scratch off the stack: SystemC threads (AT mode) run on small stacks.
    struct Scratch { alignas(32) float qx[kMaxTileSamples], qy[kMaxTileSamples], au[kMaxTileSamples], av[kMaxTileSamples];
                     alignas(32) float ct[kMaxTileSamples];
                     alignas(32) int32_t ok[kMaxTileSamples], in[kMaxTileSamples];
                     uint16_t cand[kMaxTileSamples]; };
    thread_local std::unique_ptr<Scratch> scratch;
    if (!scratch) scratch = std::make_unique<Scratch>();
    float* qx = scratch->qx; float* qy = scratch->qy; float* au = scratch->au; float* av = scratch->av;
    int32_t* ok = scratch->ok;
    uint16_t* cand = scratch->cand;  // table positions of the samples inside the bounds
    for (int li = 0; li < nlive; ++li) {
        const int b = live[li];
        const int r0 = ts.start[b << shift], r1 = ts.start[(b + 1) << shift];
        const int n = r1 - r0;
        if (!n) continue;
        const TimeBin& tb = bd.bin[size_t(b)];
        const float* X = ts.x + r0;
        const float* Y = ts.y + r0;
        const float* U = ts.u + r0;
        const float* V = ts.v + r0;
        // Bounding box of the triangle in the tile, and the bin's box (branch-free, vectorised).
        const float bx0 = std::max(cx0, tb.box[0] - fx0), bx1 = tb.box[2] - fx0;
        const float by0 = std::max(cy0, tb.box[1] - fy0), by1 = tb.box[3] - fy0;
        // The bin's box and the triangle's bounding box (branch-free, vectorised), then the
        // survivors compacted, then the bin's planes on them.
        int32_t* in = scratch->in;
        for (int j = 0; j < n; ++j)
            in[j] = (X[j] >= bx0) & (X[j] < cx1) & (X[j] <= bx1) & (Y[j] >= by0) & (Y[j] < cy1) & (Y[j] <= by1);
        int m = 0;
        for (int j = 0; j < n; ++j) {
            ok[m] = j;
            m += in[j];
        }
        if (tb.hull && tb.planes && m) {
            checks += m;
            const float ax = tb.ax, ay = tb.ay;
            for (int q = 0; q < m; ++q) {
                const int j = ok[q];
                qx[q] = X[j] - ax * U[j];
                qy[q] = Y[j] - ay * V[j];
                au[q] = std::abs(U[j]);
                av[q] = std::abs(V[j]);
            }
            for (int q = 0; q < m; ++q) in[q] = -1;
            for (int p = 0; p < tb.planes; ++p) {
                const float nx = tb.fnx[p], ny = tb.fny[p], kx = tb.fkx[p], ky = tb.fky[p];
                const float h = float(tb.h[p] - tb.nx[p] * tx0 - tb.ny[p] * ty0);
                for (int q = 0; q < m; ++q) in[q] &= -int32_t(nx * qx[q] + ny * qy[q] <= h + kx * au[q] + ky * av[q]);
            }
            int m2 = 0;
            for (int q = 0; q < m; ++q) {
                ok[m2] = ok[q];
                m2 += in[q] & 1;
            }
            m = m2;
        }
        for (int q = 0; q < m; ++q) cand[ncand + q] = uint16_t(r0 + ok[q]);
        ncand += m;
    }
    // Every candidate: today's per-sample test (the bucket reject, coverage, depth clip),
    // its coverage first in fp32 for all of them at once.
    tested = ncand;
    if (ncand) {
        fast_coverage_setup(s, tx0, ty0, geo.tile_w, geo.tile_h, fc);
        float* cx = scratch->qx; float* cy = scratch->qy; float* cu = scratch->au; float* cv = scratch->av;
        float* ct = scratch->ct;
        for (int q = 0; q < ncand; ++q) {
            const int at = cand[q];
            cx[q] = ts.x[at]; cy[q] = ts.y[at]; ct[q] = ts.t[at]; cu[q] = ts.u[at]; cv[q] = ts.v[at];
        }
        int32_t* code = scratch->in;
        if (fc.ok) fast_cover_batch(fc, s.state.cull, ncand, cx, cy, ct, cu, cv, code);
        else std::fill(code, code + ncand, -1);
        for (int q = 0; q < ncand; ++q) {
            const float xl = cx[q], yl = cy[q], t = ct[q], u = cu[q], v = cv[q];
            const float Xs = fx0 + xl, Ys = fy0 + yl;
            if (bucket_reject(s, Xs, Ys, t)) continue;
            int r = code[q];
            if (r < 0) {
                ++fallbacks;
                r = cover_double(s, double(Xs), double(Ys), t, u, v);
            }
            if (!r) continue;
            uint32_t w;
            if (!depth_clip_word(s, fmt, tx0 + int(xl), ty0 + int(yl), Xs, Ys, t, u, v, w)) continue;
            out.mask.set(ts.idx[cand[q]]);
            if (out.words) out.words[ts.idx[cand[q]]] = w;
            ++covered;
            const uint32_t k = depth_key(fmt, w);
            lo = std::min(lo, k);
            hi = std::max(hi, k);
        }
    }
    out.tested = tested;
    out.bound_checks = checks;
    out.fallbacks = fallbacks;
    out.covered = covered;
    out.full = covered == geo.samples_per_tile();
    out.zmin_key = lo;
    out.zmax_key = hi;
    return covered > 0;
}

}  // namespace

bool rasterize_tile(const TriangleSetup& s, const SamplePattern& pat, const TileGeometry& geo,
                    DepthFormat fmt, int tile_x, int tile_y, TileCoverage& out, int group) {
    const int spp = geo.n();  // samples of each pixel in this tile
    const int n = geo.samples_per_tile();
    const uint8_t* mem = &geo.members[group * spp];
    out.tile_x = tile_x;
    out.tile_y = tile_y;
    out.group = group;
    out.mask.clear(n);
    out.has_words = false;
    int tx0 = tile_x * geo.tile_w, ty0 = tile_y * geo.tile_h;
    int x0 = std::max(tx0, s.px0), x1 = std::min(tx0 + geo.tile_w - 1, s.px1);
    int y0 = std::max(ty0, s.py0), y1 = std::min(ty0 + geo.tile_h - 1, s.py1);
    int covered = 0;
    if (s.stochastic && s.tables) return rasterize_tile_hull(s, geo, fmt, tile_x, tile_y, out, group);
    out.tested = (x0 <= x1 && y0 <= y1) ? (x1 - x0 + 1) * (y1 - y0 + 1) * spp : 0;
    out.bound_checks = out.fallbacks = 0;
    if (s.stochastic) {
        // Time buckets whose screen bounds overlap this tile; a sample whose
        // time stratum (widened by a bucket for rounding) meets none of them
        // cannot be covered here, so it is skipped before its (t, u, v) is
        // even computed. Results are the same as testing it.
        constexpr int B = TriangleSetup::kTimeBuckets;
        uint32_t overlap = 0;
        const float fx0 = float(tx0), fy0 = float(ty0), fx1 = float(tx0 + geo.tile_w), fy1 = float(ty0 + geo.tile_h);
        for (int b = 0; b < B; ++b) {
            const float* bx = s.bucket_box[b];
            if (bx[0] <= fx1 && bx[2] >= fx0 && bx[1] <= fy1 && bx[3] >= fy0) overlap |= 1u << b;
        }
        bool live[16];
        int nlive = 0;
        for (int i = 0; i < spp; ++i) {
            int st = pat.time_stratum(mem[i]);
            int b0 = std::max(0, st * B / geo.spp - 1), b1 = std::min(B - 1, ((st + 1) * B + geo.spp - 1) / geo.spp);
            uint32_t m = ((2u << b1) - 1u) & ~((1u << b0) - 1u);
            live[i] = (overlap & m) != 0;
#ifdef STOCHZ_NO_BUCKET_REJECT
            live[i] = true;
#endif
            nlive += live[i];
        }
        if (!nlive) {
            out.tested = 0;
            out.covered = 0;
            out.full = false;
            return false;
        }
        out.tested = out.tested / spp * nlive;
        uint32_t lo = UINT32_MAX, hi = 0;
        for (int py = y0; py <= y1; ++py)
            for (int px = x0; px <= x1; ++px) {
                int base = ((py - ty0) * geo.tile_w + (px - tx0)) * spp;
                for (int i = 0; i < spp; ++i) {
                    if (!live[i]) continue;
                    uint32_t w;
                    if (!stochastic_sample(s, pat, fmt, px, py, mem[i], w)) continue;
                    out.mask.set(base + i);
                    ++covered;
                    uint32_t k = depth_key(fmt, w);
                    lo = std::min(lo, k);
                    hi = std::max(hi, k);
                }
            }
        out.covered = covered;
        out.full = covered == n;
        out.zmin_key = lo;
        out.zmax_key = hi;
        return covered > 0;
    }
    int64_t minX = INT64_MAX, maxX = INT64_MIN, minY = INT64_MAX, maxY = INT64_MIN;
    if (s.tables && x0 <= x1 && y0 <= y1) {
        // Hierarchical (raster.traversal=hull): the edge functions are linear,
        // so over the rectangle that holds the region's samples their extremes
        // are at its corners. Every edge non-negative everywhere: all samples
        // covered, none tested; an edge negative everywhere: none covered.
        int sx0 = 255, sx1 = 0, sy0 = 255, sy1 = 0;
        for (int i = 0; i < spp; ++i) {
            sx0 = std::min(sx0, pat.sub_x(mem[i])); sx1 = std::max(sx1, pat.sub_x(mem[i]));
            sy0 = std::min(sy0, pat.sub_y(mem[i])); sy1 = std::max(sy1, pat.sub_y(mem[i]));
        }
        const int64_t X0 = int64_t(x0) * kSubpixelScale + sx0, X1 = int64_t(x1) * kSubpixelScale + sx1;
        const int64_t Y0 = int64_t(y0) * kSubpixelScale + sy0, Y1 = int64_t(y1) * kSubpixelScale + sy1;
        bool all_in = true;
        for (int k = 0; k < 3; ++k) {
            const int64_t lo = s.a[k] * (s.a[k] > 0 ? X0 : X1) + s.b[k] * (s.b[k] > 0 ? Y0 : Y1) + s.c[k];
            const int64_t hi = s.a[k] * (s.a[k] > 0 ? X1 : X0) + s.b[k] * (s.b[k] > 0 ? Y1 : Y0) + s.c[k];
            if (hi < 0) {
                out.tested = 0;
                out.covered = 0;
                out.full = false;
                return false;
            }
            all_in = all_in && lo >= 0;
        }
        if (all_in) {
            for (int py = y0; py <= y1; ++py)
                for (int px = x0; px <= x1; ++px) {
                    const int base = ((py - ty0) * geo.tile_w + (px - tx0)) * spp;
                    for (int i = 0; i < spp; ++i) out.mask.set(base + i);
                }
            covered = (x1 - x0 + 1) * (y1 - y0 + 1) * spp;
            out.tested = 0;
            minX = X0; maxX = X1; minY = Y0; maxY = Y1;
        }
    }
    if (x0 <= x1 && y0 <= y1 && !covered) {
        int64_t off[3][16];
        for (int k = 0; k < 3; ++k)
            for (int i = 0; i < spp; ++i)
                off[k][i] = s.a[k] * pat.sub_x(mem[i]) + s.b[k] * pat.sub_y(mem[i]);
        for (int py = y0; py <= y1; ++py) {
            int64_t Yp = int64_t(py) * kSubpixelScale;
            for (int px = x0; px <= x1; ++px) {
                int64_t Xp = int64_t(px) * kSubpixelScale;
                int64_t e0 = s.a[0] * Xp + s.b[0] * Yp + s.c[0];
                int64_t e1 = s.a[1] * Xp + s.b[1] * Yp + s.c[1];
                int64_t e2 = s.a[2] * Xp + s.b[2] * Yp + s.c[2];
                int base = ((py - ty0) * geo.tile_w + (px - tx0)) * spp;
                for (int i = 0; i < spp; ++i) {
                    if ((e0 + off[0][i]) >= 0 && (e1 + off[1][i]) >= 0 && (e2 + off[2][i]) >= 0) {
                        out.mask.set(base + i);
                        ++covered;
                        int64_t X = Xp + pat.sub_x(mem[i]), Y = Yp + pat.sub_y(mem[i]);
                        minX = std::min(minX, X); maxX = std::max(maxX, X);
                        minY = std::min(minY, Y); maxY = std::max(maxY, Y);
                    }
                }
            }
        }
    }
    out.covered = covered;
    out.full = covered == n;
    if (!covered) return false;
    // v(x, y) is monotone in x and in y (see depth_plane.h): corners bound it exactly.
    const float inv = 1.0f / kSubpixelScale;
    float xs[2] = {float(minX) * inv, float(maxX) * inv};
    float ys[2] = {float(minY) * inv, float(maxY) * inv};
    uint32_t lo = UINT32_MAX, hi = 0;
    for (float x : xs)
        for (float y : ys) {
            uint32_t k = depth_key(fmt, encode_depth(fmt, s.plane.eval(x, y)));
            lo = std::min(lo, k);
            hi = std::max(hi, k);
        }
    out.zmin_key = lo;
    out.zmax_key = hi;
    return true;
}

}  // namespace stochz
