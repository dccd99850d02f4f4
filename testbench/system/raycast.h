// Independent per-sample ray caster for the 5D depth pipeline, in double
// precision and in CAMERA (view) space: no clip-space records, no edge
// functions, no depth-function descriptors. It shares with the pipeline only
// the scene, the sample pattern (same spp and seed) and the depth-format
// decoding a user would apply to depth.bin.
//
// Model (CONTRACT.md, BRIEF.md §9):
//   - Motion: each vertex's view-space position is linear in t between
//     view * model * p (shutter open) and view_close * model_close * p_close
//     (shutter close). Clip = P * view is linear, so this is exactly the
//     pipeline's linear clip-space motion.
//   - Thin lens: the ray of sample (x, y, t, u, v) leaves the lens point
//     L = (R u, R a v, 0) and passes through the point of the focus plane
//     z = -F that a pinhole camera maps to pixel (x, y):
//     Q = (x_ndc F / P00, y_ndc F / P11, -F), x_ndc = 2x/W - 1, y_ndc = 1 - 2y/H.
//   - Hit: Moller-Trumbore against every triangle at time t; kept when
//     d = z_clip / w_clip of the hit point (through P) lies in [0, 1] with w > 0.
//   - Facing: front when the triangle's normal (b - a) x (c - a) points
//     against the ray (n . dir < 0): the sign of det(x, y, w) of the lens-sheared
//     clip vertices, i.e. counter-clockwise in NDC, as CONTRACT.md states.
//   - Depth buffer: per sample, triangles in API order, each draw's compare
//     function and depth write applied to double depth, starting from 1.0.
//
// Besides the visible surface, every sample gets a "clean" flag: its ray is
// farther than margin_px (in image-plane pixels, conservatively converted
// from the angle to each edge's plane through L) from every edge of every
// triangle near it, no hit lies within depth_eps of the near or far plane,
// and the visible hit is separated from every other unculled hit by more
// than sep_eps in d. On clean samples a correct pipeline must agree exactly
// in hit / no hit, and its depth must differ only by its documented
// numerics (vertex snapping for static triangles, fp32 records and
// descriptors, quantisation).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include <glm/glm.hpp>

#include "rtl_models/render_state.h"
#include "rtl_models/sample_pattern.h"
#include "rtl_models/scene.h"

namespace stochz_ray {

using namespace stochz;

struct RayTriangle {
    glm::dvec3 open[3], close[3];  // view space
    bool moving = false;
    uint32_t draw = 0;
    RenderState state;
    bool bounded = false;          // pixel bounds valid
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    // max over vertices and shutter ends of (|x_clip| + |lens shear|) / w (same for y):
    // how far in NDC a relative rounding of the clip-space record can move the
    // triangle (infinite when a vertex is not in front of the lens plane).
    double ndc_extent = 0;
};

struct RayScene {
    int W = 0, H = 0;
    glm::dmat4 proj{1.0};
    double R = 0, F = 1, aspect = 1;
    double focal_px = 1;           // pixels per radian at the image centre (lower bound elsewhere)
    std::vector<RayTriangle> tris; // API order
};

struct RayOptions {
    double margin_px = 0.02;  // edge ambiguity margin (vertex snapping is <= 1/512 px)
    double sep_eps = 1e-4;    // depth separation of the visible hit from any other hit
    double depth_eps = 1e-5;  // near/far plane ambiguity
    double facing_eps = 1e-5; // |cos| between normal and ray below which facing is ambiguous
    int bin = 8;              // pixels per bin side for the candidate lists
};

struct RaySample {
    int draw = -1;       // visible draw, -1 = no hit
    int tri = -1;        // visible triangle (index into RayScene::tris)
    double d = 1.0;      // depth buffer value (1.0 = clear)
    double grad = 0;     // |dd/dx| + |dd/dy| of the visible triangle at the sample, per pixel
    bool clean = false;
};

// Pixel position (x, y) whose ray from lens point L passes through view-space point V (V.z < 0).
inline glm::dvec2 pixel_of(const RayScene& s, const glm::dvec3& V, const glm::dvec3& L) {
    // The ray L + k (Q - L) reaches depth V.z at k = -V.z / F, so Q = L + (V - L) F / -V.z.
    const double sc = s.F / -V.z;
    const double qx = L.x + (V.x - L.x) * sc, qy = L.y + (V.y - L.y) * sc;
    const double xn = qx * s.proj[0][0] / s.F, yn = qy * s.proj[1][1] / s.F;
    return {(xn + 1.0) * 0.5 * s.W, (1.0 - yn) * 0.5 * s.H};
}

// Throws std::invalid_argument unless the camera is a symmetric perspective one
// (the thin-lens construction above assumes it).
inline RayScene build_ray_scene(const Scene& sc) {
    RayScene s;
    s.W = sc.width;
    s.H = sc.height;
    s.proj = sc.camera.proj;
    const glm::dmat4& P = s.proj;
    if (P[2][3] != -1.0 || P[0][3] != 0.0 || P[1][3] != 0.0 || P[3][3] != 0.0 || P[2][0] != 0.0 ||
        P[2][1] != 0.0 || P[1][0] != 0.0 || P[0][1] != 0.0 || P[3][0] != 0.0 || P[3][1] != 0.0)
        throw std::invalid_argument("raycast: not a symmetric perspective projection");
    if (sc.camera.lens.defocus()) {
        s.R = sc.camera.lens.aperture_radius;
        s.F = sc.camera.lens.focus_distance;
        s.aspect = sc.camera.lens.aspect;
    }
    s.focal_px = std::min(P[0][0] * 0.5 * s.W, P[1][1] * 0.5 * s.H);
    const glm::dmat4 V0 = sc.camera.view, V1 = sc.camera.moving ? sc.camera.view_close : sc.camera.view;
    for (size_t di = 0; di < sc.draws.size(); ++di) {
        const Draw& d = sc.draws[di];
        const Mesh& m = *d.mesh;
        const Mesh& mc = d.mesh_close ? *d.mesh_close : m;
        const glm::dmat4 M0 = V0 * d.model, M1 = V1 * (d.rigid_motion ? d.model_close : d.model);
        std::vector<glm::dvec3> p0(m.positions.size()), p1(m.positions.size());
        for (size_t i = 0; i < m.positions.size(); ++i) {
            p0[i] = glm::dvec3(M0 * glm::dvec4(m.positions[i], 1.0));
            p1[i] = glm::dvec3(M1 * glm::dvec4(mc.positions[i], 1.0));
        }
        for (size_t k = 0; k + 2 < m.indices.size(); k += 3) {
            RayTriangle t;
            for (int j = 0; j < 3; ++j) {
                t.open[j] = p0[m.indices[k + j]];
                t.close[j] = p1[m.indices[k + j]];
                t.moving = t.moving || t.open[j] != t.close[j];
            }
            t.draw = uint32_t(di);
            t.state = d.state;
            for (int j = 0; j < 3; ++j)
                for (int e = 0; e < 2; ++e) {
                    const glm::dvec3& V = e ? t.close[j] : t.open[j];
                    const double w = -V.z, lens = s.R * std::abs(w / s.F - 1.0);
                    const double ex = w > 0.0 ? std::max((std::abs(P[0][0] * V.x) + P[0][0] * lens) / w,
                                                         (std::abs(P[1][1] * V.y) + P[1][1] * s.aspect * lens) / w)
                                              : std::numeric_limits<double>::infinity();
                    t.ndc_extent = std::max(t.ndc_extent, ex);
                }
            // Conservative pixel bounds. Hits have d >= 0, i.e. w >= znear: only the part of
            // the triangle's swept volume (inside the convex hull of its six open/close
            // vertices) with w >= wc = znear / 2 matters. That part lies in the hull of the
            // vertices with w >= wc and of the points where the 15 segments between
            // vertices cross w = wc. A point's pixel is linear-fractional in the lens point,
            // and the image of a convex set from any lens point is convex: the lens-square
            // corners of those points bound every sample that can hit the triangle.
            // (All vertices in front: the six vertices themselves, and the pixel of a
            // vertex is also monotone in t, so this is the tight per-time bound.)
            const double wc = 0.5 * P[3][2] / P[2][2];
            glm::dvec3 pts[6 + 15];
            int np = 0, nin = 0;
            const glm::dvec3 all[6] = {t.open[0], t.open[1], t.open[2], t.close[0], t.close[1], t.close[2]};
            for (const glm::dvec3& q : all)
                if (-q.z >= wc) { pts[np++] = q; ++nin; }
            if (nin == 0) continue;  // wholly in front of the near plane all shutter long
            if (nin < 6)
                for (int a = 0; a < 6; ++a)
                    for (int b = a + 1; b < 6; ++b) {
                        const double wa = -all[a].z, wb = -all[b].z;
                        if ((wa < wc) == (wb < wc)) continue;
                        pts[np++] = all[a] + (wc - wa) / (wb - wa) * (all[b] - all[a]);
                    }
            t.bounded = true;
            t.x0 = t.y0 = 1e300;
            t.x1 = t.y1 = -1e300;
            for (int j = 0; j < np; ++j)
                for (int su = -1; su <= 1; su += 2)
                    for (int sv = -1; sv <= 1; sv += 2) {
                        glm::dvec2 q = pixel_of(s, pts[j], glm::dvec3(s.R * su, s.R * s.aspect * sv, 0.0));
                        t.x0 = std::min(t.x0, q.x); t.x1 = std::max(t.x1, q.x);
                        t.y0 = std::min(t.y0, q.y); t.y1 = std::max(t.y1, q.y);
                    }
            if (!(t.x1 >= -1.0 && t.y1 >= -1.0 && t.x0 <= s.W + 1.0 && t.y0 <= s.H + 1.0)) continue;
            s.tris.push_back(t);
        }
    }
    return s;
}

inline bool ray_compare(CompareFunc c, double a, double b) {
    switch (c) {
        case CompareFunc::Never: return false;
        case CompareFunc::Less: return a < b;
        case CompareFunc::Equal: return a == b;
        case CompareFunc::LessEqual: return a <= b;
        case CompareFunc::Greater: return a > b;
        case CompareFunc::NotEqual: return a != b;
        case CompareFunc::GreaterEqual: return a >= b;
        case CompareFunc::Always: return true;
    }
    return false;
}

// Moller-Trumbore. Returns the ray parameter k (hit = o + k dir) or -1.
inline double moller_trumbore(const glm::dvec3& o, const glm::dvec3& dir, const glm::dvec3& a, const glm::dvec3& b,
                              const glm::dvec3& c) {
    const glm::dvec3 e1 = b - a, e2 = c - a;
    const glm::dvec3 p = glm::cross(dir, e2);
    const double det = glm::dot(e1, p);
    if (det == 0.0) return -1.0;
    const double inv = 1.0 / det;
    const glm::dvec3 tv = o - a;
    const double bu = glm::dot(tv, p) * inv;
    if (bu < 0.0 || bu > 1.0) return -1.0;
    const glm::dvec3 q = glm::cross(tv, e1);
    const double bv = glm::dot(dir, q) * inv;
    if (bv < 0.0 || bu + bv > 1.0) return -1.0;
    const double k = glm::dot(e2, q) * inv;
    return k > 0.0 ? k : -1.0;
}

inline double depth_of(const RayScene& s, const glm::dvec3& h, bool& ok) {
    const glm::dvec4 c = s.proj * glm::dvec4(h, 1.0);
    ok = c.w > 0.0;
    return c.z / c.w;
}

// How the ray relates to the triangle's boundary: +1 robustly inside (on the
// front side of L), -1 robustly outside, 0 within `theta` (radians) of an edge plane.
inline int edge_class(const glm::dvec3& L, const glm::dvec3& dirn, const glm::dvec3 V[3], double theta) {
    double s[3];
    for (int k = 0; k < 3; ++k) {
        const glm::dvec3 n = glm::cross(V[k] - L, V[(k + 1) % 3] - L);
        const double len = glm::length(n);
        s[k] = len > 0.0 ? glm::dot(n, dirn) / len : 0.0;
    }
    bool in_grown[2], in_shrunk[2];
    for (int sg = 0; sg < 2; ++sg) {
        const double g = sg ? -1.0 : 1.0;
        in_grown[sg] = g * s[0] > -theta && g * s[1] > -theta && g * s[2] > -theta;
        in_shrunk[sg] = g * s[0] > theta && g * s[1] > theta && g * s[2] > theta;
    }
    if (in_shrunk[0] || in_shrunk[1]) return 1;
    if (in_grown[0] || in_grown[1]) return 0;
    return -1;
}

// Casts every sample (depth.bin order: row-major pixels, then sample index).
inline std::vector<RaySample> cast_frame(const RayScene& s, int spp, uint64_t seed, const RayOptions& opt = {}) {
    const SamplePattern pat(spp, seed);
    const int bx = (s.W + opt.bin - 1) / opt.bin, by = (s.H + opt.bin - 1) / opt.bin;
    std::vector<std::vector<uint32_t>> bins(size_t(bx) * by);
    for (size_t i = 0; i < s.tris.size(); ++i) {
        const RayTriangle& t = s.tris[i];
        int ix0 = 0, ix1 = bx - 1, iy0 = 0, iy1 = by - 1;
        if (t.bounded) {
            ix0 = std::max(0, int(std::floor((t.x0 - 1.0) / opt.bin)));
            ix1 = std::min(bx - 1, int(std::floor((t.x1 + 1.0) / opt.bin)));
            iy0 = std::max(0, int(std::floor((t.y0 - 1.0) / opt.bin)));
            iy1 = std::min(by - 1, int(std::floor((t.y1 + 1.0) / opt.bin)));
        }
        for (int y = iy0; y <= iy1; ++y)
            for (int x = ix0; x <= ix1; ++x) bins[size_t(y) * bx + x].push_back(uint32_t(i));
    }
    const double theta = opt.margin_px / s.focal_px;
    std::vector<RaySample> out(size_t(s.W) * s.H * spp);
    std::vector<double> hit_d;
    std::vector<glm::dvec3> Vs;
    for (int py = 0; py < s.H; ++py)
        for (int px = 0; px < s.W; ++px) {
            const std::vector<uint32_t>& cand = bins[size_t(py / opt.bin) * bx + px / opt.bin];
            for (int i = 0; i < spp; ++i) {
                const double x = px + pat.sub_x(i) / 256.0, y = py + pat.sub_y(i) / 256.0;
                const SampleTUV q = pat.tuv(px, py, i);
                const double tt = q.t;
                const glm::dvec3 L(s.R * double(q.u), s.R * s.aspect * double(q.v), 0.0);
                auto ray_dir = [&](double xx, double yy) {
                    const double xn = 2.0 * xx / s.W - 1.0, yn = 1.0 - 2.0 * yy / s.H;
                    return glm::dvec3(xn * s.F / s.proj[0][0], yn * s.F / s.proj[1][1], -s.F) - L;
                };
                const glm::dvec3 dir = ray_dir(x, y);
                const glm::dvec3 dirn = glm::normalize(dir);
                RaySample& r = out[(size_t(py) * s.W + px) * spp + i];
                bool clean = true;
                hit_d.clear();
                glm::dvec3 vis[3] = {glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
                for (uint32_t ti : cand) {
                    const RayTriangle& t = s.tris[ti];
                    if (t.bounded && (x < t.x0 - 1.0 || x > t.x1 + 1.0 || y < t.y0 - 1.0 || y > t.y1 + 1.0)) continue;
                    glm::dvec3 V[3];
                    for (int j = 0; j < 3; ++j) V[j] = t.moving ? t.open[j] + tt * (t.close[j] - t.open[j]) : t.open[j];
                    // Facing (CONTRACT.md: counter-clockwise in NDC seen from L).
                    const glm::dvec3 n = glm::cross(V[1] - V[0], V[2] - V[0]);
                    const double nl = glm::length(n);
                    const double cosang = nl > 0.0 ? glm::dot(n, dirn) / nl : 0.0;
                    const bool front = cosang < 0.0;
                    const bool culled = (t.state.cull == CullMode::Back && !front) ||
                                        (t.state.cull == CullMode::Front && front);
                    const bool robust_facing = std::abs(cosang) > opt.facing_eps;
                    if (culled && robust_facing) continue;
                    if (!robust_facing && t.state.cull != CullMode::None) clean = false;
                    if (edge_class(L, dirn, V, theta) == 0) clean = false;
                    const double k = moller_trumbore(L, dir, V[0], V[1], V[2]);
                    if (k < 0.0) continue;
                    bool okw;
                    const double d = depth_of(s, L + k * dir, okw);
                    if (!okw) continue;
                    if (std::abs(d) < opt.depth_eps || std::abs(d - 1.0) < opt.depth_eps) clean = false;
                    if (!(d >= 0.0 && d <= 1.0)) continue;
                    if (culled) continue;
                    hit_d.push_back(d);
                    if (!ray_compare(t.state.compare, d, r.d) || !t.state.depth_write) continue;
                    r.d = d;
                    r.draw = int(t.draw);
                    r.tri = int(ti);
                    for (int j = 0; j < 3; ++j) vis[j] = V[j];
                }
                if (r.tri >= 0) {
                    int same = 0;
                    for (double d : hit_d) {
                        if (d == r.d && !same) { same = 1; continue; }
                        if (std::abs(d - r.d) <= opt.sep_eps) clean = false;
                    }
                    // Screen gradient of d on the visible triangle's plane at this (t, u, v).
                    const glm::dvec3 n = glm::cross(vis[1] - vis[0], vis[2] - vis[0]);
                    auto plane_d = [&](double xx, double yy) {
                        const glm::dvec3 dd = ray_dir(xx, yy);
                        const double k = glm::dot(n, vis[0] - L) / glm::dot(n, dd);
                        bool okw;
                        return depth_of(s, L + k * dd, okw);
                    };
                    const double h = 1.0 / 256.0;
                    r.grad = (std::abs(plane_d(x + h, y) - plane_d(x - h, y)) +
                              std::abs(plane_d(x, y + h) - plane_d(x, y - h))) / (2.0 * h);
                }
                r.clean = clean;
            }
        }
    return out;
}

}  // namespace stochz_ray
