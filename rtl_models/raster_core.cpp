#include "raster_core.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace stochz {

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
    // Screen bounds: a vertex's projection is monotone in t and in each lens
    // coordinate (linear over linear), so over a time interval the corners
    // (interval ends, u, v in {-1, 1}) bound it. The triangle's bounds are
    // kept per time bucket (a cheap per-sample reject) and their union is the
    // bounding box. A vertex at w <= 0 at a bucket end: no bound.
    auto vertex_at = [&](int k, double t, glm::dvec3& P, double& c) {
        P = s.hom.open[k] + t * (s.hom.close[k] - s.hom.open[k]);
        c = s.hom.coc_open[k] + t * (s.hom.coc_close[k] - s.hom.coc_open[k]);
    };
    // Only points in front of the near plane (w >= near_w) can pass the
    // per-sample depth clip. A vertex contributes its projection at the
    // bucket ends where it is in front; an edge that crosses w = near_w
    // contributes the point where it does, whose x_p lies between its
    // vertices' x_p (linear in t, so between the bucket ends' values) and
    // whose w is near_w. Every bucket is thereby bounded.
    const double wn = g.near_w > 0.0 ? g.near_w * (1.0 - 1e-9) : 0.0;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    bool bounded = true;
    for (int b = 0; b < TriangleSetup::kTimeBuckets; ++b) {
        double bx0 = 1e300, bx1 = -1e300, by0 = 1e300, by1 = -1e300;
        bool bb = true;
        auto add = [&](double xp, double yp, double w, double c) {
            for (int su = -1; su <= 1; su += 2)
                for (int sv = -1; sv <= 1; sv += 2) {
                    double X = (xp + c * g.lens_x * su) / w, Y = (yp + c * g.lens_y * sv) / w;
                    bx0 = std::min(bx0, X); bx1 = std::max(bx1, X);
                    by0 = std::min(by0, Y); by1 = std::max(by1, Y);
                }
        };
        glm::dvec3 P[3][2];
        double C[3][2];
        for (int k = 0; k < 3; ++k)
            for (int end = 0; end < 2; ++end) vertex_at(k, double(b + end) / TriangleSetup::kTimeBuckets, P[k][end], C[k][end]);
        for (int k = 0; k < 3; ++k)
            for (int end = 0; end < 2; ++end)
                if (P[k][end].z >= wn && P[k][end].z > 0.0) add(P[k][end].x, P[k][end].y, P[k][end].z, C[k][end]);
        for (int k = 0; k < 3 && bb; ++k) {
            int j = (k + 1) % 3;
            double wlo = std::min({P[k][0].z, P[k][1].z, P[j][0].z, P[j][1].z});
            double whi = std::max({P[k][0].z, P[k][1].z, P[j][0].z, P[j][1].z});
            if (!(wlo < wn && whi >= wn)) continue;  // the edge never crosses the near plane here
            if (!(wn > 0.0)) { bb = false; break; }
            double xl = std::min({P[k][0].x, P[k][1].x, P[j][0].x, P[j][1].x});
            double xh = std::max({P[k][0].x, P[k][1].x, P[j][0].x, P[j][1].x});
            double yl = std::min({P[k][0].y, P[k][1].y, P[j][0].y, P[j][1].y});
            double yh = std::max({P[k][0].y, P[k][1].y, P[j][0].y, P[j][1].y});
            double cn = double(g.c0) + double(g.c1) * wn;  // the lens shear at w = near_w
            add(xl, yl, wn, cn);
            add(xh, yh, wn, cn);
            add(xl, yh, wn, cn);
            add(xh, yl, wn, cn);
        }
        if (!bb) {
            bounded = false;
            bx0 = by0 = -1e30; bx1 = by1 = 1e30;
        }
        // Widen by a pixel so float rounding of the box never rejects a covered sample.
        s.bucket_box[b][0] = float(std::max(bx0 - 1.0, -1e30));
        s.bucket_box[b][1] = float(std::max(by0 - 1.0, -1e30));
        s.bucket_box[b][2] = float(std::min(bx1 + 1.0, 1e30));
        s.bucket_box[b][3] = float(std::min(by1 + 1.0, 1e30));
        x0 = std::min(x0, bx0); x1 = std::max(x1, bx1);
        y0 = std::min(y0, by0); y1 = std::max(y1, by1);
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
    return SetupResult::Ok;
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

bool stochastic_sample(const TriangleSetup& s, const SamplePattern& pat, DepthFormat fmt, int px, int py, int i,
                       uint32_t& word) {
    const SampleTUV q = pat.tuv(px, py, i);
    const DepthGlobals& g = *s.globals;
    const double t = q.t, u = q.u, v = q.v;
    {
        int b = std::min(TriangleSetup::kTimeBuckets - 1, int(q.t * TriangleSetup::kTimeBuckets));
        const float* bx = s.bucket_box[b];
        const float X = float(px) + float(pat.sub_x(i)) * (1.0f / kSubpixelScale);
        const float Y = float(py) + float(pat.sub_y(i)) * (1.0f / kSubpixelScale);
#ifndef STOCHZ_NO_BUCKET_REJECT  // (a build without it checks that the bounds are conservative)
        if (X < bx[0] || X > bx[2] || Y < bx[1] || Y > bx[3]) return false;
#endif
    }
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
    const double X = double(pat.sub_x(i)) / kSubpixelScale + px, Y = double(pat.sub_y(i)) / kSubpixelScale + py;
    for (int k = 0; k < 3; ++k) {
        glm::dvec3 n = glm::cross(P[(k + 1) % 3], P[(k + 2) % 3]) * sg;
        double e = n.x * X + n.y * Y + n.z;
        // Shared edges give exactly negated e for the two triangles; a tie goes
        // to the triangle whose edge normal points right, or down (top-left).
        if (e < 0.0 || (e == 0.0 && !(n.x > 0.0 || (n.x == 0.0 && n.y > 0.0)))) return false;
    }
    float val = s.eval_depth(px, py, float(X), float(Y), q.t, q.u, q.v);
    if (!(val >= 0.0f && val <= 1.0f)) return false;  // depth clip; also rejects NaN
    word = encode_depth(fmt, val);
    return true;
}

SetupResult setup_triangle(const ClipTriangle& tri, const TileGeometry& geo, DepthFormat fmt,
                           TriangleSetup& s, const DepthGlobals* globals, bool defocus6) {
    s.state = RenderState::from_flags(tri.flags);
    s.draw = tri.draw;
    s.stochastic = false;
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

bool rasterize_tile(const TriangleSetup& s, const SamplePattern& pat, const TileGeometry& geo,
                    DepthFormat fmt, int tile_x, int tile_y, TileCoverage& out, int group) {
    const int spp = geo.n();  // samples of each pixel in this tile
    const int n = geo.samples_per_tile();
    const uint8_t* mem = &geo.members[group * spp];
    out.tile_x = tile_x;
    out.tile_y = tile_y;
    out.group = group;
    out.mask.clear(n);
    int tx0 = tile_x * geo.tile_w, ty0 = tile_y * geo.tile_h;
    int x0 = std::max(tx0, s.px0), x1 = std::min(tx0 + geo.tile_w - 1, s.px1);
    int y0 = std::max(ty0, s.py0), y1 = std::min(ty0 + geo.tile_h - 1, s.py1);
    int covered = 0;
    out.tested = (x0 <= x1 && y0 <= y1) ? (x1 - x0 + 1) * (y1 - y0 + 1) * spp : 0;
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
    if (x0 <= x1 && y0 <= y1) {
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
