#include "stochastic_bounds.h"

#include <algorithm>
#include <cmath>

namespace stochz {

namespace {
inline double near_w_inside(const DepthGlobals& g) { return g.near_w > 0.0 ? g.near_w * (1.0 - 1e-9) : 0.0; }

struct VertexAt {
    double x, y, w, c;
};
inline VertexAt vertex_at(const HomogeneousTriangle& h, int k, double t) {
    const glm::dvec3 P = h.open[k] + t * (h.close[k] - h.open[k]);
    return {P.x, P.y, P.z, h.coc_open[k] + t * (h.coc_close[k] - h.coc_open[k])};
}
float round_down(double v) {
    float f = float(v);
    return double(f) > v ? std::nextafter(f, -INFINITY) : f;
}
float round_up(double v) {
    float f = float(v);
    return double(f) < v ? std::nextafter(f, INFINITY) : f;
}
}  // namespace

bool interval_screen_box(const HomogeneousTriangle& h, const DepthGlobals& g, double t0, double t1, double box[4]) {
    // Only points in front of the near plane (w >= near_w) can pass the
    // per-sample depth clip. A vertex contributes its projection at the
    // interval ends where it is in front (its projection is monotone in t and
    // in each lens coordinate: linear over linear, so the corners bound it); an
    // edge that crosses w = near_w contributes the point where it does, whose
    // x_p lies between its vertices' x_p (linear in t, so between the interval
    // ends' values) and whose w is near_w.
    const double wn = near_w_inside(g);
    double bx0 = 1e300, bx1 = -1e300, by0 = 1e300, by1 = -1e300;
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
        for (int end = 0; end < 2; ++end) {
            const double t = end ? t1 : t0;
            P[k][end] = h.open[k] + t * (h.close[k] - h.open[k]);
            C[k][end] = h.coc_open[k] + t * (h.coc_close[k] - h.coc_open[k]);
        }
    for (int k = 0; k < 3; ++k)
        for (int end = 0; end < 2; ++end)
            if (P[k][end].z >= wn && P[k][end].z > 0.0) add(P[k][end].x, P[k][end].y, P[k][end].z, C[k][end]);
    for (int k = 0; k < 3; ++k) {
        int j = (k + 1) % 3;
        double wlo = std::min({P[k][0].z, P[k][1].z, P[j][0].z, P[j][1].z});
        double whi = std::max({P[k][0].z, P[k][1].z, P[j][0].z, P[j][1].z});
        if (!(wlo < wn && whi >= wn)) continue;  // the edge never crosses the near plane here
        if (!(wn > 0.0)) return false;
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
    box[0] = bx0; box[1] = by0; box[2] = bx1; box[3] = by1;
    return true;
}

double screen_motion_px(const HomogeneousTriangle& h, const DepthGlobals& g) {
    const double wn = near_w_inside(g);
    double m = 0.0;
    for (int k = 0; k < 3; ++k) {
        VertexAt a = vertex_at(h, k, 0.0), b = vertex_at(h, k, 1.0);
        if (!(a.w >= wn && a.w > 0.0 && b.w >= wn && b.w > 0.0)) return -1.0;
        const double dx = b.x / b.w - a.x / a.w, dy = b.y / b.w - a.y / a.w;
        const double dax = b.c / b.w * g.lens_x - a.c / a.w * g.lens_x;
        const double day = b.c / b.w * g.lens_y - a.c / a.w * g.lens_y;
        m = std::max(m, std::sqrt(dx * dx + dy * dy) + std::abs(dax) + std::abs(day));
    }
    return m;
}

void make_time_bins(const HomogeneousTriangle& h, const DepthGlobals& g, int max_bins, double px_per_bin,
                    StochasticBounds& out) {
    const double motion = screen_motion_px(h, g);
    int lk = 0;
    if (motion < 0.0) {
        lk = 4;  // a vertex crosses the near plane at a shutter end: bins as fine as the brute buckets
    } else {
        const double want = std::ceil(motion / px_per_bin);
        while ((1 << lk) < want && (1 << lk) < max_bins) ++lk;
    }
    while ((1 << lk) > max_bins) --lk;
    const int K = 1 << lk;
    out.bins = K;
    out.log2_bins = lk;
    out.bin.resize(size_t(K));
    const double wn = near_w_inside(g);

    // Vertices at the K + 1 bin boundaries.
    struct Proj { double sx, sy, al, be; bool front; };
    thread_local std::vector<Proj> pr;
    pr.resize(size_t(K + 1) * 3);
    for (int b = 0; b <= K; ++b)
        for (int k = 0; k < 3; ++k) {
            const VertexAt v = vertex_at(h, k, double(b) / K);
            Proj& p = pr[size_t(b) * 3 + size_t(k)];
            p.front = v.w >= wn && v.w > 0.0;
            if (p.front) {
                p.sx = v.x / v.w;
                p.sy = v.y / v.w;
                p.al = v.c * g.lens_x / v.w;
                p.be = v.c * g.lens_y / v.w;
            }
        }
    for (int b = 0; b < K; ++b) {
        TimeBin& tb = out.bin[size_t(b)];
        const Proj* e0 = &pr[size_t(b) * 3];
        const Proj* e1 = &pr[size_t(b + 1) * 3];
        const bool front = e0[0].front && e0[1].front && e0[2].front && e1[0].front && e1[1].front && e1[2].front;
        if (!front) {
            tb.hull = false;
            tb.planes = 0;
            tb.ax = tb.ay = 0.0f;
            tb.dx = tb.dy = 0.0;
            double bx[4];
            if (interval_screen_box(h, g, double(b) / K, double(b + 1) / K, bx)) {
                // Widened by a pixel, as the brute traversal's bucket boxes.
                tb.box[0] = float(std::max(bx[0] - 1.0, -1e30));
                tb.box[1] = float(std::max(bx[1] - 1.0, -1e30));
                tb.box[2] = float(std::min(bx[2] + 1.0, 1e30));
                tb.box[3] = float(std::min(bx[3] + 1.0, 1e30));
            } else {
                tb.box[0] = tb.box[1] = -1e30f;
                tb.box[2] = tb.box[3] = 1e30f;
            }
            continue;
        }
        tb.hull = true;
        const Proj* pts[6] = {&e0[0], &e0[1], &e0[2], &e1[0], &e1[1], &e1[2]};
        double al0 = 1e300, al1 = -1e300, be0 = 1e300, be1 = -1e300, maxabs = 0.0;
        for (const Proj* p : pts) {
            al0 = std::min(al0, p->al); al1 = std::max(al1, p->al);
            be0 = std::min(be0, p->be); be1 = std::max(be1, p->be);
            maxabs = std::max({maxabs, std::abs(p->sx), std::abs(p->sy)});
        }
        tb.ax = float(0.5 * (al0 + al1));
        tb.ay = float(0.5 * (be0 + be1));
        // Spread around the rounded centre, grown a little for the rounding of the test.
        tb.dx = std::max(al1 - double(tb.ax), double(tb.ax) - al0) * (1.0 + 1e-9) + 1e-9;
        tb.dy = std::max(be1 - double(tb.ay), double(tb.ay) - be0) * (1.0 + 1e-9) + 1e-9;
        int np = 0;
        auto add_dir = [&](double nx, double ny) {
            double hh = -1e300;
            for (const Proj* p : pts) hh = std::max(hh, nx * p->sx + ny * p->sy);
            tb.nx[np] = nx;
            tb.ny[np] = ny;
            // Slack for the fp32 test and the double rounding of h (n is a unit vector).
            tb.h[np] = hh + 1e-3 + 1e-12 * maxabs;
            ++np;
        };
        add_dir(1, 0);
        add_dir(-1, 0);
        add_dir(0, 1);
        add_dir(0, -1);
        // Without lens shear the axis planes are the bin's box, which the
        // traversal tests anyway: keep them for the box, drop them from the planes.
        const bool lens = al1 > al0 || be1 > be0 || al0 != 0.0 || be0 != 0.0;
        const int first = lens ? 0 : 4;
        // The triangle's outward edge normals half-way through the bin.
        double mx[3], my[3];
        for (int k = 0; k < 3; ++k) {
            mx[k] = 0.5 * (e0[k].sx + e1[k].sx);
            my[k] = 0.5 * (e0[k].sy + e1[k].sy);
        }
        for (int k = 0; k < 3; ++k) {
            const int i = (k + 1) % 3, j = (k + 2) % 3;
            const double ex = mx[j] - mx[i], ey = my[j] - my[i];
            const double len = std::sqrt(ex * ex + ey * ey);
            if (!(len > 1e-9)) continue;
            double nx = ey / len, ny = -ex / len;
            if (nx * (mx[k] - mx[i]) + ny * (my[k] - my[i]) > 0.0) { nx = -nx; ny = -ny; }
            add_dir(nx, ny);
        }
        // Across the mean motion (the swept hull's long sides).
        double vx = 0, vy = 0;
        for (int k = 0; k < 3; ++k) {
            vx += e1[k].sx - e0[k].sx;
            vy += e1[k].sy - e0[k].sy;
        }
        const double vl = std::sqrt(vx * vx + vy * vy);
        if (vl > 1e-6 && np + 2 <= TimeBin::kMaxPlanes) {
            add_dir(vy / vl, -vx / vl);
            add_dir(-vy / vl, vx / vl);
        }
        // Box over every lens position: the compensated box shifted by the shear's range.
        const double sx = std::abs(double(tb.ax)) + tb.dx, sy = std::abs(double(tb.ay)) + tb.dy;
        tb.box[0] = round_down(-tb.h[1] - sx);
        tb.box[2] = round_up(tb.h[0] + sx);
        tb.box[1] = round_down(-tb.h[3] - sy);
        tb.box[3] = round_up(tb.h[2] + sy);
        int m = 0;
        for (int p = first; p < np; ++p, ++m) {
            tb.nx[m] = tb.nx[p];
            tb.ny[m] = tb.ny[p];
            tb.h[m] = tb.h[p];
            tb.fnx[m] = float(tb.nx[m]);
            tb.fny[m] = float(tb.ny[m]);
            tb.fkx[m] = round_up(std::abs(tb.nx[m]) * tb.dx);
            tb.fky[m] = round_up(std::abs(tb.ny[m]) * tb.dy);
        }
        tb.planes = m;
    }
    const int groups = (K + StochasticBounds::kGroup - 1) / StochasticBounds::kGroup;
    out.group_box.resize(size_t(groups));
    for (int gi = 0; gi < groups; ++gi) {
        std::array<float, 4> u = {1e30f, 1e30f, -1e30f, -1e30f};
        for (int b = gi * StochasticBounds::kGroup; b < std::min(K, (gi + 1) * StochasticBounds::kGroup); ++b) {
            const float* bx = out.bin[size_t(b)].box;
            u[0] = std::min(u[0], bx[0]); u[1] = std::min(u[1], bx[1]);
            u[2] = std::max(u[2], bx[2]); u[3] = std::max(u[3], bx[3]);
        }
        out.group_box[size_t(gi)] = u;
    }
}

}  // namespace stochz
