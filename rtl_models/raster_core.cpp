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

SetupResult setup_triangle(const ClipTriangle& tri, const TileGeometry& geo, DepthFormat fmt,
                           TriangleSetup& s) {
    if (!tri.is_static()) return SetupResult::NotStatic;
    s.state = RenderState::from_flags(tri.flags);
    s.draw = tri.draw;

    double X[3], Y[3], v[3];
    int64_t XI[3], YI[3];
    const double W = geo.width, H = geo.height;
    for (int i = 0; i < 3; ++i) {
        const glm::vec4& p = tri.open[i];
        double w = p.w;
        if (!(w > 0.0)) return SetupResult::Degenerate;  // the clipper keeps w > 0
        double sx = (double(p.x) / w + 1.0) * 0.5 * W;
        double sy = (1.0 - double(p.y) / w) * 0.5 * H;
        if (!std::isfinite(sx) || !std::isfinite(sy)) return SetupResult::Degenerate;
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
