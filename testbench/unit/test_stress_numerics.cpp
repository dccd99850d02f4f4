// Numerical stress suite of the depth descriptors (Paper III's open question:
// is interpolating depth from fp32 coefficients stable enough?).
//
// For every descriptor kind -- the static DepthPlane and the five 5D
// depth functions -- and a set of stress cases (near-plane vertices,
// slivers, tiny and huge scene scales, a far-away camera, triangles turning
// edge-on during the shutter or over the lens, triangles straddling the
// focus plane, the tiny and zero motion / aperture limits) it measures, for
// Paper III's screen form and for the pipeline's local form
// (raster.descriptor_origin=local, depth_function.h),
//   - max |fp32 eval - exact| over samples inside the triangle with d in [0, 1]
//     (exact: reference_depth in long double; for the static plane, the plane
//     through the snapped vertices in long double);
//   - depth-order inversions between two triangles that cross each other at a
//     small dihedral angle: samples covered by both where sign(dA - dB) of the
//     fp32 values differs from the exact sign (fp32 ties count; exact ties do not).
// Then it drives triangle setup and stochastic_sample() with degenerate input
// (edge-on at the sample's time, w = 0 vertices, zero area, extreme magnitudes)
// and checks that no NaN or Inf reaches a stored word.
//
// Measured table and the command that regenerates it: docs/NUMERICS.md, "Stress suite".
//   build/testbench/stochz_unit_tests --gtest_filter='StressNumerics*'
#include <gtest/gtest.h>

#include <array>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "rtl_models/depth_format.h"
#include "rtl_models/depth_function.h"
#include "rtl_models/depth_plane.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {

using LD = long double;
constexpr double kLsb24 = 1.0 / 16777215.0;

// ---- camera rig -------------------------------------------------------------------

struct Rig {
    int W = 640, H = 360;
    double yfov = 0.9, znear = 0.5, zfar = 80.0;
    double R = 0.08, F = 6.0, lens_aspect = 1.0;  // lens used by the lens kinds only
    glm::dmat4 proj() const { return make_perspective_d3d(yfov, double(W) / H, znear, zfar); }
    Rig scaled(double s) const {
        Rig r = *this;
        r.znear *= s;
        r.zfar *= s;
        r.R *= s;
        r.F *= s;
        return r;
    }
};

enum class Fn { Static, Translation, VertexMotion, Defocus8, Defocus6, MotionDefocus };
constexpr Fn kFns[] = {Fn::Static, Fn::Translation, Fn::VertexMotion, Fn::Defocus8, Fn::Defocus6, Fn::MotionDefocus};
const char* fn_name(Fn f) {
    static const char* n[] = {"static_plane", "translation", "vertex_motion", "defocus8", "defocus6", "motion_defocus"};
    return n[int(f)];
}
bool fn_lens(Fn f) { return f == Fn::Defocus8 || f == Fn::Defocus6 || f == Fn::MotionDefocus; }
bool fn_motion(Fn f) { return f == Fn::Translation || f == Fn::VertexMotion || f == Fn::MotionDefocus; }
bool fn_rigid(Fn f) { return f == Fn::Translation; }
DepthFunctionKind fn_kind(Fn f) {
    switch (f) {
        case Fn::Translation: return DepthFunctionKind::Translation;
        case Fn::VertexMotion: return DepthFunctionKind::VertexMotion;
        case Fn::Defocus8: return DepthFunctionKind::Defocus8;
        case Fn::Defocus6: return DepthFunctionKind::Defocus6;
        case Fn::MotionDefocus: return DepthFunctionKind::MotionDefocus;
        default: return DepthFunctionKind::StaticPlane;
    }
}

// The effective lens of a fn under a rig (no lens for the non-lens kinds).
struct TestLens {
    double c0 = 0, c1 = 0, xi = 1;
};
TestLens lens_of(const Rig& r, bool lens) {
    TestLens l;
    const glm::dmat4 P = r.proj();
    l.xi = r.lens_aspect * P[1][1] / P[0][0];
    if (lens && r.R > 0) {
        l.c0 = -P[0][0] * r.R;
        l.c1 = P[0][0] * r.R / r.F;
    }
    return l;
}

// ---- geometry ------------------------------------------------------------------------

struct VTri {
    glm::dvec3 p0[3], p1[3];  // view space at shutter open / close
};

glm::dvec3 centroid(const glm::dvec3 p[3]) { return (p[0] + p[1] + p[2]) / 3.0; }

// The front end's fp32 record of a view-space triangle.
ClipTriangle to_clip(const VTri& v, const Rig& r, const TestLens& l) {
    const glm::dmat4 P = r.proj();
    ClipTriangle t;
    for (int k = 0; k < 3; ++k) {
        t.open[k] = glm::vec4(P * glm::dvec4(v.p0[k], 1.0));
        t.close[k] = glm::vec4(P * glm::dvec4(v.p1[k], 1.0));
        if (l.c0 != 0.0 || l.c1 != 0.0) {
            t.coc_open[k] = float(l.c0 + l.c1 * double(t.open[k].w));
            t.coc_close[k] = float(l.c0 + l.c1 * double(t.close[k].w));
        }
    }
    RenderState st;
    st.cull = CullMode::None;
    t.flags = st.flags();
    return t;
}

// B = A rotated by `angle` about an axis in A's open plane through each time's centroid:
// B crosses A along a line through the centroid at every t; a translating A gives a
// translating B.
VTri crossing_partner(const VTri& a, std::mt19937& rng, double angle) {
    std::uniform_real_distribution<double> U(0.0, 6.283185307179586);
    const glm::dvec3 e1 = glm::normalize(a.p0[1] - a.p0[0]);
    const glm::dvec3 n = glm::normalize(glm::cross(a.p0[1] - a.p0[0], a.p0[2] - a.p0[0]));
    const glm::dvec3 e2 = glm::cross(n, e1);
    const double phi = U(rng);
    const glm::dvec3 axis = std::cos(phi) * e1 + std::sin(phi) * e2;
    const glm::dmat3 Rm(glm::rotate(glm::dmat4(1.0), angle, axis));
    VTri b;
    const glm::dvec3 c0 = centroid(a.p0), c1 = centroid(a.p1);
    for (int k = 0; k < 3; ++k) {
        b.p0[k] = c0 + Rm * (a.p0[k] - c0);
        b.p1[k] = c1 + Rm * (a.p1[k] - c1);
    }
    return b;
}

// ---- one prepared triangle: what the pipeline evaluates, and the exact reference ------------

struct Prepared {
    bool ok = false;
    Fn fn;
    ClipTriangle clip;
    DepthGlobals g;
    TriangleSetup setup;            // static plane (integer coverage, snapped)
    double sx[3], sy[3], v[3];      // static: snapped positions and per-vertex values
    DepthFunction f;                // 5D descriptor
    int W, H;
    bool comp = false;              // v = 1 - d
};

Prepared prepare(const VTri& tri, Fn fn, const Rig& r, bool complementary) {
    Prepared p;
    p.comp = complementary;
    const DepthFormat fmt = complementary ? DepthFormat::Float32Complementary : DepthFormat::Float32;
    p.fn = fn;
    p.W = r.W;
    p.H = r.H;
    const TestLens l = lens_of(r, fn_lens(fn));
    p.clip = to_clip(tri, r, l);
    p.g = make_depth_globals(r.proj(), l.c0, l.c1, l.xi, r.W, r.H, fmt);
    if (fn == Fn::Static) {
        for (int k = 0; k < 3; ++k) p.clip.close[k] = p.clip.open[k];
        TileGeometry geo;
        geo.width = r.W;
        geo.height = r.H;
        geo.spp = 4;
        if (setup_triangle(p.clip, geo, fmt, p.setup) != SetupResult::Ok) return p;
        for (int k = 0; k < 3; ++k) {
            const glm::vec4& q = p.clip.open[k];
            const double w = q.w;
            p.sx[k] = double(std::llround((double(q.x) / w + 1.0) * 0.5 * r.W * kSubpixelScale)) / kSubpixelScale;
            p.sy[k] = double(std::llround((1.0 - double(q.y) / w) * 0.5 * r.H * kSubpixelScale)) / kSubpixelScale;
            p.v[k] = complementary ? (w - double(q.z)) / w : double(q.z) / w;
        }
        p.ok = true;
        return p;
    }
    p.f = make_depth_function(fn_kind(fn), to_homogeneous(p.clip, r.W, r.H), p.g);
    p.ok = true;
    for (int i = 0; i < depth_function_coefficients(p.f.kind); ++i) p.ok = p.ok && std::isfinite(p.f.k[i]);
    return p;
}

// Sheared pixel-homogeneous vertices of the record at (t, u, v), long double.
void sheared(const Prepared& p, LD t, LD u, LD v, LD P[3][3]) {
    const LD xi = -(LD)p.g.lens_y / (0.5L * p.H);
    for (int k = 0; k < 3; ++k) {
        LD c[4];
        for (int i = 0; i < 4; ++i) c[i] = (LD)p.clip.open[k][i] + t * ((LD)p.clip.close[k][i] - p.clip.open[k][i]);
        const LD coc = (LD)p.clip.coc_open[k] + t * ((LD)p.clip.coc_close[k] - p.clip.coc_open[k]);
        const LD cx = c[0] + coc * u, cy = c[1] + coc * xi * v, w = c[3];
        P[k][0] = (cx + w) * 0.5L * p.W;
        P[k][1] = (w - cy) * 0.5L * p.H;
        P[k][2] = w;
    }
}

// Is sample (x, y) at (t, u, v) inside? Static: the pipeline's integer edge test
// (snapped); 5D: exact long-double edge functions of the sheared vertices.
bool inside(const Prepared& p, double x, double y, double t, double u, double v) {
    if (p.fn == Fn::Static) {
        const int64_t X = std::llround(x * kSubpixelScale), Y = std::llround(y * kSubpixelScale);
        for (int k = 0; k < 3; ++k)
            if (p.setup.a[k] * X + p.setup.b[k] * Y + p.setup.c[k] < 0) return false;
        return true;
    }
    LD P[3][3];
    sheared(p, t, u, v, P);
    const LD D = P[0][0] * (P[1][1] * P[2][2] - P[1][2] * P[2][1]) - P[0][1] * (P[1][0] * P[2][2] - P[1][2] * P[2][0]) +
                 P[0][2] * (P[1][0] * P[2][1] - P[1][1] * P[2][0]);
    if (D == 0) return false;
    for (int k = 0; k < 3; ++k) {
        const LD* a = P[(k + 1) % 3];
        const LD* b = P[(k + 2) % 3];
        const LD e = (a[1] * b[2] - a[2] * b[1]) * x + (a[2] * b[0] - a[0] * b[2]) * y + (a[0] * b[1] - a[1] * b[0]);
        if (e * D < 0) return false;
    }
    return true;
}

LD exact_depth(const Prepared& p, double x, double y, double t, double u, double v) {
    if (p.fn == Fn::Static) {
        const LD x1 = (LD)p.sx[1] - p.sx[0], y1 = (LD)p.sy[1] - p.sy[0];
        const LD x2 = (LD)p.sx[2] - p.sx[0], y2 = (LD)p.sy[2] - p.sy[0];
        const LD area = x1 * y2 - x2 * y1;
        const LD dx = (LD)x - p.sx[0], dy = (LD)y - p.sy[0];
        const LD b1 = (dx * y2 - x2 * dy) / area, b2 = (x1 * dy - dx * y1) / area;
        return (LD)p.v[0] + b1 * ((LD)p.v[1] - p.v[0]) + b2 * ((LD)p.v[2] - p.v[0]);
    }
    return reference_depth(p.clip, p.g, p.W, p.H, x, y, t, u, v, p.comp);
}

// The pipeline's default form (raster.descriptor_origin=local): the descriptor
// of the sample's 8x8 block, expanded around that block's point in (x, y, t, u, v)
// (local_expansion) from the record's vertices, evaluated at the sample.
float fp32_depth_local(const Prepared& p, double x, double y, double t, double u, double v) {
    if (p.fn == Fn::Static) return p.setup.plane.eval(float(x), float(y));
    const HomogeneousTriangle h = to_homogeneous(p.clip, p.W, p.H);
    const int bx = int(std::floor(x)) & ~7, by = int(std::floor(y)) & ~7;
    const DepthExpansion e = local_expansion(p.f.kind, h, p.g, make_depth_windows(h, p.g), bx, by);
    const DepthFunction f = make_local_depth_function(p.f.kind, h, p.g, e);
    return f.eval(float(x), float(y), float(t), float(u), float(v), p.g);
}

float fp32_depth(const Prepared& p, double x, double y, double t, double u, double v) {
    if (p.fn == Fn::Static) return p.setup.plane.eval(float(x), float(y));
    return p.f.eval(float(x), float(y), float(t), float(u), float(v), p.g);
}

// A sample position inside triangle p at (t, u, v): a random point of the sheared
// triangle (positive barycentrics of the clip-space vertices), projected and put on
// the 1/256 grid; false if it lands off screen, outside, or outside d in [0, 1].
bool sample_inside(const Prepared& p, std::mt19937& rng, double t, double u, double v, double& x, double& y) {
    std::uniform_real_distribution<double> U01(0.0, 1.0);
    for (int attempt = 0; attempt < 40; ++attempt) {
        double b1 = U01(rng), b2 = U01(rng);
        if (b1 + b2 > 1.0) { b1 = 1.0 - b1; b2 = 1.0 - b2; }
        const double bb[3] = {1.0 - b1 - b2, b1, b2};
        LD P[3][3];
        sheared(p, p.fn == Fn::Static ? 0 : t, u, v, P);
        LD X = 0, Y = 0, Wt = 0;
        for (int k = 0; k < 3; ++k) { X += bb[k] * P[k][0]; Y += bb[k] * P[k][1]; Wt += bb[k] * P[k][2]; }
        if (!(Wt > 0)) continue;
        x = std::round(double(X / Wt) * kSubpixelScale) / kSubpixelScale;
        y = std::round(double(Y / Wt) * kSubpixelScale) / kSubpixelScale;
        if (!(x >= 0.0 && x < p.W && y >= 0.0 && y < p.H)) continue;
        if (!inside(p, x, y, t, u, v)) continue;
        const LD d = exact_depth(p, x, y, t, u, v);
        if (!(d >= 0 && d <= 1)) continue;
        return true;
    }
    return false;
}

// ---- stress cases --------------------------------------------------------------------------

struct Gen {
    std::mt19937& rng;
    const Rig& rig;
    Fn fn;
    double U() { return std::uniform_real_distribution<double>(-1.0, 1.0)(rng); }
    double U01() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }
    glm::dvec3 V3() { return {U(), U(), U()}; }
    // Motion of the kind's style: a common shift, per-vertex shifts, or none.
    void move(VTri& t, double scale) {
        // Always the same draws, so every kind sees the same triangles.
        const glm::dvec3 s(U() * 0.4 * scale, U() * 0.4 * scale, U() * 0.6 * scale);
        for (int k = 0; k < 3; ++k) {
            const glm::dvec3 own(U() * 0.4 * scale, U() * 0.4 * scale, U() * 0.6 * scale);
            t.p1[k] = t.p0[k];
            if (fn_motion(fn)) t.p1[k] += fn_rigid(fn) ? s : own;
        }
    }
};

struct Case {
    std::string name;
    Rig rig;
    std::function<VTri(Gen&)> make;   // triangle A
    double cross_angle = 2e-3;        // dihedral angle of the crossing partner B (radians)
    bool complementary = false;       // globals of float32_complementary: v = 1 - d
};

VTri baseline_tri(Gen& g, double scale = 1.0, double dist = 1.0) {
    VTri t;
    const glm::dvec3 c(g.U() * 2 * dist, g.U() * 1.2 * dist, -(4 + 3 * (g.U() + 1)) * dist);
    for (int k = 0; k < 3; ++k) t.p0[k] = c + glm::dvec3(g.U(), g.U(), g.U() * 0.5) * scale;
    return t;
}

// Triangle around centre c lying in the plane through c spanned by the view ray
// direction and a random axis a perpendicular to it (edge-on for a pinhole), with
// e = a x d the plane's normal.
struct EdgeOnFrame {
    glm::dvec3 c, d, a, e;
    glm::dvec3 q[3];  // in-plane offsets (a and d components)
};
EdgeOnFrame edge_on_frame(Gen& g, double size) {
    EdgeOnFrame f;
    f.c = glm::dvec3(g.U() * 1.5, g.U() * 0.9, -(4 + 2 * (g.U() + 1)));
    f.d = glm::normalize(f.c);
    glm::dvec3 r = glm::normalize(glm::cross(f.d, g.V3()));
    f.a = r;
    f.e = glm::cross(f.a, f.d);
    for (int k = 0; k < 3; ++k) {
        const double ang = 2.0943951023931953 * k + 0.3 * g.U();
        f.q[k] = size * (std::cos(ang) * f.a + 0.8 * std::sin(ang) * f.d);
    }
    return f;
}

std::vector<Case> stress_cases() {
    std::vector<Case> cs;
    const Rig base;
    cs.push_back({"baseline", base, [](Gen& g) { VTri t = baseline_tri(g); g.move(t, 1.0); return t; }});

    {   // A vertex just beyond a tiny near plane (w -> 0+); moving kinds carry it
        // behind the eye (w < 0) by shutter close: the unclipped 5D path.
        Rig r = base;
        r.znear = 0.01;
        cs.push_back({"near_plane_w0", r, [](Gen& g) {
            VTri t = baseline_tri(g);
            const double w = 0.0101 + 0.02 * g.U01();
            t.p0[0] = glm::dvec3(g.U() * 0.5 * w, g.U() * 0.3 * w, -w);
            g.move(t, 1.0);
            if (fn_motion(g.fn)) {
                if (fn_rigid(g.fn)) for (int k = 0; k < 3; ++k) t.p1[k].z += 0.05;
                else t.p1[0].z = 0.04;
            }
            return t;
        }});
    }
    // Slivers: 150 px long, 0.05-0.5 px wide, and steep in depth along their length.
    cs.push_back({"sliver", base, [](Gen& g) {
        VTri t;
        const glm::dvec3 c(g.U() * 2, g.U() * 1.2, -(4 + 3 * (g.U() + 1)));
        const double ang = g.U() * 3.14159;
        const glm::dvec3 dir(std::cos(ang), std::sin(ang), 0.0), perp(-std::sin(ang), std::cos(ang), 0.0);
        const double px = -c.z / 480.0;  // ~1 px at this depth (focal ~ 370-480 px)
        const double width = px * (0.05 + 0.45 * g.U01());
        t.p0[0] = c + 1.5 * dir + glm::dvec3(0, 0, 1.5 * g.U());
        t.p0[1] = c - 1.5 * dir + glm::dvec3(0, 0, 1.5 * g.U());
        t.p0[2] = c + width * perp + 0.3 * g.U() * dir;
        g.move(t, 0.2);
        return t;
    }, 2e-2});
    // Scene scale 1e-3 and 1e4 (near, far, lens and geometry scaled together).
    cs.push_back({"scale_1e-3", base.scaled(1e-3), [](Gen& g) {
        VTri t = baseline_tri(g, 1e-3, 1e-3); g.move(t, 1e-3); return t; }});
    cs.push_back({"scale_1e4", base.scaled(1e4), [](Gen& g) {
        VTri t = baseline_tri(g, 1e4, 1e4); g.move(t, 1e4); return t; }});
    {   // Camera far away: objects ~1e4 away, d within 1e-4 of 1 for near = 0.5.
        Rig r = base;
        r.zfar = 2e4;
        r.R = 2.0;
        r.F = 8e3;
        auto far = [](Gen& g) { VTri t = baseline_tri(g, 300.0, 1.5e3); g.move(t, 300.0); return t; };
        cs.push_back({"far_camera", r, far});
        cs.push_back({"far_camera_complementary", r, far, 2e-3, true});
    }
    {   // Edge-on during the shutter (D(t) has a root t0 in [0.2, 0.8]); half of the
        // samples within 1e-3 of t0. Translation: the plane sweeps through the eye;
        // per-vertex motion: it rotates through edge-on; static: grazing at 1e-3;
        // defocus: the plane passes through the lens (edge-on for some (u, v)).
        auto t0_of = [](Gen& g) { return 0.2 + 0.6 * g.U01(); };
        cs.push_back({"edge_on_shutter", base, [t0_of](Gen& g) {
            EdgeOnFrame f = edge_on_frame(g, 0.8);
            VTri t;
            const double t0 = t0_of(g), r = g.U();
            if (fn_rigid(g.fn)) {
                const double s = 0.3;
                for (int k = 0; k < 3; ++k) {
                    t.p0[k] = f.c + f.q[k] - s * t0 * f.e;
                    t.p1[k] = f.c + f.q[k] + s * (1.0 - t0) * f.e;
                }
            } else if (fn_motion(g.fn)) {
                // Rotate about a by th0 at open and th1 at close: the e-components
                // (1-t) sin th0 + t sin th1 of all vertices vanish together at t0.
                const double s1 = 0.2, s0 = -s1 * t0 / (1.0 - t0);
                const double th0 = std::asin(s0), th1 = std::asin(s1);
                for (int k = 0; k < 3; ++k) {
                    const double qa = glm::dot(f.q[k], f.a), qd = glm::dot(f.q[k], f.d);
                    t.p0[k] = f.c + qa * f.a + qd * (std::cos(th0) * f.d + std::sin(th0) * f.e);
                    t.p1[k] = f.c + qa * f.a + qd * (std::cos(th1) * f.d + std::sin(th1) * f.e);
                }
            } else {
                const double s = fn_lens(g.fn) ? 0.08 * 0.8 * r : 1e-3 * glm::length(f.c) * r;
                for (int k = 0; k < 3; ++k) t.p0[k] = t.p1[k] = f.c + f.q[k] + s * f.e;
            }
            return t;
        }});
    }
    {   // Straddling the focus plane: vertex depths 0.5 F, F, 2 F (c changes sign).
        cs.push_back({"focus_straddle", base, [](Gen& g) {
            VTri t;
            const double F = 6.0, z[3] = {0.5 * F, F, 2.0 * F};
            for (int k = 0; k < 3; ++k) {
                const double w = z[k] * (1.0 + 0.1 * g.U());
                t.p0[k] = glm::dvec3((g.U() * 0.6) * w, (g.U() * 0.35) * w, -w);
            }
            g.move(t, 1.0);
            return t;
        }});
    }
    {   // The limits: motion 1e-7 of the baseline and aperture 1e-7 of the baseline.
        Rig r = base;
        r.R *= 1e-7;
        cs.push_back({"tiny_motion_aperture", r, [](Gen& g) { VTri t = baseline_tri(g); g.move(t, 1e-7); return t; }});
    }
    {   // Exactly zero motion and aperture with the 5D descriptors forced.
        Rig r = base;
        r.R = 0.0;
        cs.push_back({"zero_motion_aperture", r, [](Gen& g) { VTri t = baseline_tri(g); g.move(t, 0.0); return t; }});
    }
    return cs;
}

// Screen area (px^2, signed) of the triangle sheared to (t, u, v): the conditioning of
// the descriptor (its error grows like 1/area, see docs/NUMERICS.md).
double screen_area(const Prepared& p, double t, double u, double v) {
    LD P[3][3];
    sheared(p, p.fn == Fn::Static ? 0 : t, u, v, P);
    LD sx[3], sy[3];
    for (int k = 0; k < 3; ++k) { sx[k] = P[k][0] / P[k][2]; sy[k] = P[k][1] / P[k][2]; }
    return double(0.5L * ((sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0])));
}

struct Stats {
    size_t samples = 0, nonfinite = 0, pairs = 0, inversions = 0, fp32_ties = 0, skipped = 0;
    double max_err = 0;      // all samples
    double max_err_1px = 0;  // samples of triangles with screen area >= 1 px^2 at the sample's (t, u, v)
    double inv_band = 0;     // largest exact |dA - dB| of an inversion
    size_t inversions_local = 0;  // the same with the local form
    double inv_band_local = 0;
    double min_area = 1e300; // smallest |screen area| sampled
    double max_err_local = 0, max_err_local_1px = 0;  // the same with the local form
    void add(double err, double err_local, double area) {
        max_err = std::max(max_err, err);
        max_err_local = std::max(max_err_local, err_local);
        if (std::abs(area) >= 1.0) {
            max_err_1px = std::max(max_err_1px, err);
            max_err_local_1px = std::max(max_err_local_1px, err_local);
        }
        min_area = std::min(min_area, std::abs(area));
    }
};

Stats run_case(const Case& c, Fn fn, int tris, int per_tri) {
    // Geometry from the case alone (every kind sees the same triangles); samples per kind.
    uint32_t h = 2166136261u;  // FNV-1a of the case name
    for (char ch : c.name) h = (h ^ uint8_t(ch)) * 16777619u;
    std::mt19937 rng(h), rng_s(h * 131u + unsigned(fn) * 7u + 1u);
    Stats st;
    Gen g{rng, c.rig, fn}, gs{rng_s, c.rig, fn};
    const bool edge_on = c.name == "edge_on_shutter";
    for (int n = 0; n < tris; ++n) {
        VTri ta = c.make(g);
        VTri tb = crossing_partner(ta, rng, c.cross_angle);
        Prepared A = prepare(ta, fn, c.rig, c.complementary), B = prepare(tb, fn, c.rig, c.complementary);
        if (!A.ok) { ++st.skipped; continue; }
        // Edge-on: the root of D(t) for the sampler, found in long double on the record.
        double t0 = -1;
        if (edge_on && fn_motion(fn)) {
            auto Dat = [&](LD t) {
                LD P[3][3];
                sheared(A, t, 0, 0, P);
                return P[0][0] * (P[1][1] * P[2][2] - P[1][2] * P[2][1]) - P[0][1] * (P[1][0] * P[2][2] - P[1][2] * P[2][0]) +
                       P[0][2] * (P[1][0] * P[2][1] - P[1][1] * P[2][0]);
            };
            LD lo = 0, hi = 1;
            if (Dat(lo) * Dat(hi) < 0) {
                for (int it = 0; it < 80; ++it) {
                    LD mid = 0.5L * (lo + hi);
                    if (Dat(lo) * Dat(mid) <= 0) hi = mid; else lo = mid;
                }
                t0 = double(lo);
            }
        }
        for (int s = 0; s < per_tri; ++s) {
            double t = fn_motion(fn) ? gs.U01() : 0.0;
            if (t0 >= 0 && s % 2) t = std::clamp(t0 + 1e-3 * gs.U(), 0.0, 1.0);
            t = double(float(t));
            double u = 0, v = 0;
            if (fn_lens(fn)) {
                do { u = gs.U(); v = gs.U(); } while (u * u + v * v > 1.0);
                u = double(float(u));
                v = double(float(v));
            }
            double x, y;
            if (!sample_inside(A, rng_s, t, u, v, x, y)) continue;
            const LD ea = exact_depth(A, x, y, t, u, v);
            const float fa = fp32_depth(A, x, y, t, u, v), la = fp32_depth_local(A, x, y, t, u, v);
            ++st.samples;
            if (!std::isfinite(fa) || !std::isfinite(la)) { ++st.nonfinite; continue; }
            st.add(double(std::fabs((LD)fa - ea)), double(std::fabs((LD)la - ea)), screen_area(A, t, u, v));
            if (!B.ok || !inside(B, x, y, t, u, v)) continue;
            const LD eb = exact_depth(B, x, y, t, u, v);
            if (!(eb >= 0 && eb <= 1)) continue;
            const float fb = fp32_depth(B, x, y, t, u, v), lb = fp32_depth_local(B, x, y, t, u, v);
            if (!std::isfinite(fb) || !std::isfinite(lb)) { ++st.nonfinite; continue; }
            st.add(double(std::fabs((LD)fb - eb)), double(std::fabs((LD)lb - eb)), screen_area(B, t, u, v));
            if (ea == eb) continue;  // exact tie
            ++st.pairs;
            const int se = ea < eb ? -1 : 1, sf = fa < fb ? -1 : (fa > fb ? 1 : 0), sl = la < lb ? -1 : (la > lb ? 1 : 0);
            if (sf != se) {
                ++st.inversions;
                st.fp32_ties += sf == 0;
                st.inv_band = std::max(st.inv_band, double(std::fabs(ea - eb)));
            }
            if (sl != se) {
                ++st.inversions_local;
                st.inv_band_local = std::max(st.inv_band_local, double(std::fabs(ea - eb)));
            }
        }
    }
    return st;
}

// Measured max |fp32 - exact| in units of 2^-24 (LSB24), {all samples, samples of
// triangles >= 1 px^2}, per case, in kFns order (docs/NUMERICS.md, "Stress suite").
// The test holds each at 2x the measured value + 2 LSB24: a regression guard with
// headroom for compiler differences, not a claim that these errors are acceptable.
struct Measured {
    double all, ge1px;
};
const std::map<std::string, std::array<Measured, 6>>& measured() {
    static const std::map<std::string, std::array<Measured, 6>> m = {
        {"baseline", {{{1.462, 1.462}, {200.2, 52.42}, {380.5, 101.8}, {328.2, 19.82}, {2196, 19.09}, {127.4, 60.62}}}},
        {"near_plane_w0", {{{292.7, 292.7}, {2547, 2547}, {564, 564}, {889.9, 889.9}, {785, 404.2}, {175.7, 175.7}}}},
        {"sliver", {{{4.598, 4.598}, {507.4, 51.41}, {1798, 143.7}, {7394, 321.9}, {1379, 218.5}, {1068, 400.7}}}},
        {"scale_1e-3", {{{2.219, 2.219}, {129.6, 129.6}, {179.9, 80.46}, {1397, 57.06}, {808.3, 181.4}, {533, 533}}}},
        {"scale_1e4", {{{1.741, 1.741}, {8.793, 8.793}, {968.8, 123.1}, {951.8, 62.58}, {240.7, 56.13}, {479.9, 57.93}}}},
        {"far_camera", {{{1.604, 1.429}, {2.401, 2.401}, {2.207, 2.207}, {2.668, 2.668}, {2.537, 2.537}, {2.221, 2.221}}}},
        {"far_camera_complementary", {{{0, 0}, {1.45, 1.45}, {1.409, 1.409}, {1.684, 1.684}, {1.549, 1.549}, {1.405, 1.405}}}},
        {"edge_on_shutter", {{{925.7, 51.01}, {1.384e+06, 394}, {1.766e+05, 1101}, {1.697e+04, 790.9}, {1.704e+04, 914.4}, {1.274e+04, 448.8}}}},
        {"focus_straddle", {{{23.38, 23.38}, {940.1, 940.1}, {2576, 2576}, {1219, 562.1}, {1435, 1435}, {359.2, 185.7}}}},
        {"tiny_motion_aperture", {{{1.571, 1.571}, {14.86, 14.86}, {20.2, 20.2}, {15.88, 15.88}, {16.34, 16.34}, {12.08, 12.08}}}},
        {"zero_motion_aperture", {{{1.439, 1.439}, {36.55, 36.55}, {29.57, 29.57}, {35.24, 35.24}, {36.9, 36.9}, {19.57, 19.57}}}},
    };
    return m;
}
// The same for the local form, the pipeline's default (raster.descriptor_origin=local;
// the static plane does not change).
const std::map<std::string, std::array<Measured, 6>>& measured_local() {
    static const std::map<std::string, std::array<Measured, 6>> m = {
        {"baseline", {{{1.462, 1.462}, {5.946, 2.59}, {30.2, 23.55}, {9.871, 3.09}, {5.926, 2.755}, {9.985, 3.49}}}},
        {"near_plane_w0", {{{292.7, 292.7}, {336.9, 336.9}, {181.3, 181.3}, {18.37, 12.15}, {8.806, 8.806}, {11.99, 11.99}}}},
        {"sliver", {{{4.598, 4.598}, {11.61, 2.556}, {4268, 17.31}, {50.47, 8.306}, {13.88, 7.433}, {84.97, 45.76}}}},
        {"scale_1e-3", {{{2.219, 2.219}, {14.25, 14.25}, {38, 34.86}, {8.465, 2.802}, {20.33, 5.412}, {7.217, 6.821}}}},
        {"scale_1e4", {{{1.741, 1.741}, {2.631, 2.631}, {68.09, 20.5}, {30.2, 2.75}, {5.654, 2.732}, {61.74, 3.725}}}},
        {"far_camera", {{{1.604, 1.429}, {2.401, 2.401}, {2.207, 2.207}, {2.668, 2.668}, {2.537, 2.537}, {2.221, 2.221}}}},
        {"far_camera_complementary", {{{0, 0}, {1.45, 1.45}, {1.409, 1.409}, {1.684, 1.684}, {1.549, 1.549}, {1.405, 1.405}}}},
        {"edge_on_shutter", {{{925.7, 51.01}, {7.4e+04, 16.99}, {1.1e+04, 332.7}, {254.6, 19.86}, {666.9, 15.61}, {645.8, 67.54}}}},
        {"focus_straddle", {{{23.38, 23.38}, {41.43, 41.43}, {21.98, 15.27}, {606.2, 10.56}, {99.99, 26.27}, {2214, 76.55}}}},
        {"tiny_motion_aperture", {{{1.571, 1.571}, {2.792, 2.792}, {2.653, 2.653}, {2.661, 2.661}, {2.727, 2.727}, {3.879, 3.879}}}},
        {"zero_motion_aperture", {{{1.439, 1.439}, {2.669, 2.669}, {2.529, 2.529}, {2.825, 2.825}, {2.748, 2.748}, {2.691, 2.691}}}},
    };
    return m;
}
double bound(double measured_lsb24) { return 2.0 * measured_lsb24 + 2.0; }

}  // namespace

TEST(StressNumerics, DescriptorErrorAndInversions) {
    const std::vector<Case> cases = stress_cases();
    for (const Case& c : cases)
        for (Fn fn : kFns) {
            Stats st = run_case(c, fn, 300, 40);
            std::printf("[stress] case=%s fn=%s samples=%zu max_err=%.3g max_err_lsb24=%.3f max_err_lsb24_area_ge_1px=%.3f "
                        "inversions=%zu of %zu fp32_ties=%zu inv_band_lsb24=%.3f min_area_px=%.2g nonfinite=%zu skipped=%zu "
                        "local_lsb24=%.3f local_lsb24_area_ge_1px=%.3f local_inversions=%zu local_inv_band_lsb24=%.3f\n",
                        c.name.c_str(), fn_name(fn), st.samples, st.max_err, st.max_err / kLsb24, st.max_err_1px / kLsb24,
                        st.inversions, st.pairs, st.fp32_ties, st.inv_band / kLsb24, st.min_area, st.nonfinite, st.skipped,
                        st.max_err_local / kLsb24, st.max_err_local_1px / kLsb24, st.inversions_local,
                        st.inv_band_local / kLsb24);
            EXPECT_GT(st.samples, 1000u) << c.name << " " << fn_name(fn) << ": sampler starved";
            EXPECT_EQ(st.nonfinite, 0u) << c.name << " " << fn_name(fn);
            const Measured& m = measured().at(c.name)[size_t(fn)];
            EXPECT_LE(st.max_err / kLsb24, bound(m.all)) << c.name << " " << fn_name(fn);
            EXPECT_LE(st.max_err_1px / kLsb24, bound(m.ge1px)) << c.name << " " << fn_name(fn);
            const Measured& ml = measured_local().at(c.name)[size_t(fn)];
            EXPECT_LE(st.max_err_local / kLsb24, bound(ml.all)) << c.name << " " << fn_name(fn) << " (local)";
            EXPECT_LE(st.max_err_local_1px / kLsb24, bound(ml.ge1px)) << c.name << " " << fn_name(fn) << " (local)";
            // On triangles of at least a pixel the local form is never worse than the screen one.
            EXPECT_LE(st.max_err_local_1px, st.max_err_1px * 1.05 + 2 * kLsb24) << c.name << " " << fn_name(fn);
            // Inversions: at a 2e-3 rad crossing they stay below 1.5% of the pairs (measured
            // <= 0.6%), except where fp32 d cannot resolve the pair at all (far camera, d
            // within 5e-5 of 1: ~98% ties). Complementary float keeps the static plane's
            // order there (measured 5 of 11853).
            const double rate = st.pairs ? double(st.inversions) / double(st.pairs) : 0.0;
            const double rate_local = st.pairs ? double(st.inversions_local) / double(st.pairs) : 0.0;
            if (c.name == "far_camera_complementary" && fn == Fn::Static) {
                EXPECT_LE(rate, 1e-3);
            } else if (c.name.rfind("far_camera", 0) != 0) {
                EXPECT_LE(rate, 0.015) << c.name << " " << fn_name(fn);
                EXPECT_LE(rate_local, 0.015) << c.name << " " << fn_name(fn) << " (local)";
            }
            EXPECT_GT(st.pairs, 5000u) << c.name << " " << fn_name(fn) << ": too few crossing samples";
        }
}

// ---- degenerate input: no NaN or Inf reaches a stored word -----------------------------------

namespace {

struct Degenerate {
    std::string name;
    ClipTriangle tri;
};

// Clip-space records that stress setup and per-sample evaluation. `lens` adds each
// vertex's circle of confusion c0 + c1 w (as the front end does), `motion` keeps the
// close positions, otherwise close = open.
std::vector<Degenerate> degenerate_records(const Rig& r, bool motion, bool lens) {
    const glm::dmat4 P = r.proj();
    const TestLens l = lens_of(r, true);
    auto clip = [&](glm::dvec3 v) { return glm::vec4(P * glm::dvec4(v, 1.0)); };
    auto rec = [&](glm::vec4 a0, glm::vec4 a1, glm::vec4 a2, glm::vec4 b0, glm::vec4 b1, glm::vec4 b2) {
        ClipTriangle t;
        t.open[0] = a0; t.open[1] = a1; t.open[2] = a2;
        t.close[0] = b0; t.close[1] = b1; t.close[2] = b2;
        if (!motion)
            for (int k = 0; k < 3; ++k) t.close[k] = t.open[k];
        if (lens)
            for (int k = 0; k < 3; ++k) {
                t.coc_open[k] = float(l.c0 + l.c1 * double(t.open[k].w));
                t.coc_close[k] = float(l.c0 + l.c1 * double(t.close[k].w));
                if (!std::isfinite(t.coc_open[k])) t.coc_open[k] = 0;
                if (!std::isfinite(t.coc_close[k])) t.coc_close[k] = 0;
            }
        RenderState st;
        st.cull = CullMode::None;
        t.flags = st.flags();
        return t;
    };
    auto same = [&](glm::vec4 a0, glm::vec4 a1, glm::vec4 a2) { return rec(a0, a1, a2, a0, a1, a2); };
    std::vector<Degenerate> out;
    const glm::vec4 A = clip({-0.8, -0.5, -4.0}), B = clip({0.9, -0.4, -5.0}), C = clip({0.1, 0.8, -4.5});
    const glm::vec4 A1 = clip({-0.6, -0.4, -4.2}), B1 = clip({1.1, -0.2, -5.3}), C1 = clip({0.2, 1.0, -4.0});
    out.push_back({"well_formed", rec(A, B, C, A1, B1, C1)});
    // Edge-on exactly at t = 0.5: the plane through the eye at mid-shutter (rotation
    // about an axis through the centroid, symmetric angles).
    {
        const glm::dvec3 c(0.2, 0.1, -4.0), d = glm::normalize(c), a = glm::normalize(glm::cross(d, glm::dvec3(0, 1, 0.3)));
        const glm::dvec3 e = glm::cross(a, d);
        glm::vec4 o[3], cl[3];
        for (int k = 0; k < 3; ++k) {
            const double ang = 2.0943951023931953 * k;
            const double qa = std::cos(ang), qd = 0.8 * std::sin(ang);
            o[k] = clip(c + qa * a + qd * (std::cos(-0.6) * d + std::sin(-0.6) * e));
            cl[k] = clip(c + qa * a + qd * (std::cos(0.6) * d + std::sin(0.6) * e));
        }
        out.push_back({"edge_on_mid_shutter", rec(o[0], o[1], o[2], cl[0], cl[1], cl[2])});
        out.push_back({"edge_on_translation", rec(clip(c + a - 0.2 * e), clip(c - a + 0.5 * d - 0.2 * e), clip(c + 0.3 * a - 0.7 * d - 0.2 * e),
                                                  clip(c + a + 0.2 * e), clip(c - a + 0.5 * d + 0.2 * e), clip(c + 0.3 * a - 0.7 * d + 0.2 * e))});
        out.push_back({"edge_on_static", same(clip(c + a), clip(c - a + 0.5 * d), clip(c + 0.3 * a - 0.7 * d))});
    }
    // w = 0 vertices (in the eye's plane) and a vertex behind the eye.
    const glm::vec4 W0 = clip({0.3, 0.2, 0.0}), Wneg = clip({0.3, 0.2, 2.0});
    out.push_back({"w0_open", rec(W0, B, C, A1, B1, C1)});
    out.push_back({"w0_both", rec(W0, B, C, W0, B1, C1)});
    out.push_back({"w0_all", same(W0, clip({-0.3, 0.5, 0.0}), clip({0.1, -0.4, 0.0}))});
    out.push_back({"w_negative_vertex", rec(Wneg, B, C, Wneg, B1, C1)});
    out.push_back({"w_crosses_zero", rec(clip({0.1, 0.1, -0.3}), B, C, clip({0.1, 0.1, 0.3}), B1, C1)});
    out.push_back({"w_all_negative", same(clip({0.3, 0.2, 2.0}), clip({-0.3, 0.5, 3.0}), clip({0.1, -0.4, 1.0}))});
    // Zero area: collinear (moving along their line), coincident, a point.
    out.push_back({"collinear", rec(A, (A + B) * 0.5f, B, A1, (A1 + B1) * 0.5f, B1)});
    out.push_back({"two_coincident", rec(A, A, C, A1, A1, C1)});
    out.push_back({"point", rec(A, A, A, A1, A1, A1)});
    // Near/far crossing during the shutter (d leaves [0, 1]).
    out.push_back({"crosses_near_plane", rec(clip({0.0, 0.0, -0.6}), B, C, clip({0.0, 0.0, -0.2}), B1, C1)});
    out.push_back({"crosses_far_plane", rec(clip({0.0, 0.0, -70.0}), B, C, clip({0.0, 0.0, -95.0}), B1, C1)});
    // Extreme magnitudes (finite fp32 records; z = a w + b as the projection gives).
    const double pa = -P[2][2], pb = P[3][2];
    auto hv = [&](double x, double y, double w) { return glm::vec4(float(x), float(y), float(pa * w + pb), float(w)); };
    for (double m : {1e10, 1e20, 1e30, 3e38}) {
        const std::string n = std::to_string(int(std::log10(m)));
        out.push_back({"huge_xy_" + n, rec(hv(-m, -m, 5), hv(m, -m, 5), hv(0, m, 5), hv(-0.5 * m, -m, 5), hv(m, -m, 5), hv(0, m, 5.1))});
        out.push_back({"huge_w_" + n, rec(hv(-m, -m, m), hv(m, -m, m), hv(0, m, m), hv(-0.5 * m, -m, m), hv(m, -m, 0.98 * m), hv(0, m, m))});
        out.push_back({"one_huge_vertex_" + n, rec(hv(m, m, 5), B, C, hv(m, -m, 5), B1, C1)});
    }
    for (double m : {1e-20, 1e-30, 1e-40}) {
        const std::string n = std::to_string(int(std::log10(m)));
        // w -> 0+ at every vertex (d = a + b / w far below 0: all samples depth-clipped).
        out.push_back({"tiny_w_" + n, rec(hv(-m, -m, m), hv(m, -m, m), hv(0, m, m), hv(-m, -m, 1.2 * m), hv(m, -0.5 * m, m), hv(0, m, m))});
        // A triangle of size m around a normal vertex.
        const glm::vec4 dx(float(m), 0, 0, 0), dy(0, float(m), 0, 0);
        out.push_back({"tiny_triangle_" + n, rec(A, A + dx, A + dy, A1, A1 + dx, A1 + dy)});
    }
    return out;
}

}  // namespace

TEST(StressNumerics, NoNonFiniteReachesTheBuffer) {
    Rig r;
    r.W = 64;
    r.H = 36;
    const int spp = 16;
    const SamplePattern pat(spp, 3);
    TileGeometry geo;
    geo.width = r.W;
    geo.height = r.H;
    geo.spp = spp;
    geo.init_groups(pat);
    const TestLens l = lens_of(r, true);
    size_t setups = 0, accepted = 0, wild = 0;
    std::map<std::string, size_t> wild_by, accepted_by;
    std::map<SetupResult, size_t> results;
    for (DescriptorOrigin origin : {DescriptorOrigin::Screen, DescriptorOrigin::Local})
    for (DepthFormat fmt : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Float32, DepthFormat::Float32Complementary}) {
        DepthGlobals g = make_depth_globals(r.proj(), l.c0, l.c1, l.xi, r.W, r.H, fmt);
        g.origin = origin;
        for (int mode = 0; mode < 4; ++mode) {
            // motion only, lens only, both, neither (the static integer path; the same in every origin)
            if (mode == 3 && origin != DescriptorOrigin::Screen) continue;
            const bool motion = mode == 0 || mode == 2, lens = mode == 1 || mode == 2;
            for (const Degenerate& dg : degenerate_records(r, motion, lens))
                for (bool d6 : {false, true}) {
                    // The static integer path trusts the front end's clipping (0 <= z <= w,
                    // |x|, |y| <= 32 w); outside it the int64 snap overflows (DISABLED_ test
                    // below) and z < 0 gives non-finite planes. Feed it only what the clipper emits.
                    if (mode == 3) {
                        bool in_contract = true;
                        for (const glm::vec4& q : dg.tri.open)
                            in_contract = in_contract && q.z >= 0.0f && q.z <= q.w && std::abs(q.x) <= 32.0f * q.w &&
                                          std::abs(q.y) <= 32.0f * q.w;
                        if (!in_contract) continue;
                    }
                    if (d6 && !lens) continue;
                    TriangleSetup s;
                    const SetupResult res = setup_triangle(dg.tri, geo, fmt, s, &g, d6);
                    ++setups;
                    ++results[res];
                    const std::string what = dg.name + " fmt=" + format_name(fmt) + " motion=" + std::to_string(motion) +
                                             " lens=" + std::to_string(lens) + " d6=" + std::to_string(d6) +
                                             (origin == DescriptorOrigin::Local ? " local" : " screen");
                    ASSERT_TRUE(res == SetupResult::Ok || res == SetupResult::Degenerate || res == SetupResult::Culled ||
                                res == SetupResult::OutsideScreen) << what;
                    if (res != SetupResult::Ok) continue;
                    if (!s.stochastic) {
                        ASSERT_TRUE(std::isfinite(s.plane.A) && std::isfinite(s.plane.B) && std::isfinite(s.plane.C)) << what;
                        for (int ty = 0; ty < geo.tiles_y(); ++ty)
                            for (int tx = 0; tx < geo.tiles_x(); ++tx) {
                                TileCoverage cov;
                                if (!rasterize_tile(s, pat, geo, fmt, tx, ty, cov)) continue;
                                for (int k = 0; k < geo.samples_per_tile(); ++k) {
                                    if (!cov.mask.test(k)) continue;
                                    const int pix = k / spp, px = tx * geo.tile_w + pix % geo.tile_w, py = ty * geo.tile_h + pix / geo.tile_w;
                                    const double d = decode_depth(fmt, sample_depth_word(s.plane, pat, fmt, px, py, geo.member(0, k % spp)));
                                    ASSERT_TRUE(std::isfinite(d) && d >= 0.0 && d <= 1.0) << what;
                                    ++accepted;
                                }
                            }
                        continue;
                    }
                    for (int i = 0; i < depth_function_coefficients(s.fn.kind); ++i) ASSERT_TRUE(std::isfinite(s.fn.k[i])) << what;
                    ASSERT_TRUE(s.px0 >= 0 && s.px1 < r.W && s.py0 >= 0 && s.py1 < r.H && s.px0 <= s.px1 && s.py0 <= s.py1) << what;
                    for (int py = s.py0; py <= s.py1; ++py)
                        for (int px = s.px0; px <= s.px1; ++px)
                            for (int i = 0; i < spp; ++i) {
                                uint32_t word = 0;
                                if (!stochastic_sample(s, pat, fmt, px, py, i, word)) continue;
                                ++accepted;
                                ++accepted_by[dg.name];
                                const double d = decode_depth(fmt, word);
                                ASSERT_TRUE(std::isfinite(d) && d >= 0.0 && d <= 1.0) << what << " pixel " << px << "," << py;
                                // Informational: accepted samples far from the exact depth.
                                const SampleTUV q = pat.tuv(px, py, i);
                                const LD ex = reference_depth(dg.tri, g, r.W, r.H, px + pat.sub_x(i) / 256.0L,
                                                              py + pat.sub_y(i) / 256.0L, q.t, q.u, q.v, is_complementary(fmt));
                                const double exd = is_complementary(fmt) ? 1.0 - double(ex) : double(ex);
                                if (!(std::abs(exd - d) <= 1e-3)) {
                                    ++wild;
                                    ++wild_by[dg.name + (motion ? " motion" : "") + (lens ? " lens" : "")];
                                }
                            }
                    // The tile path: bounds ordered, every covered sample's key inside them.
                    for (int ty = 0; ty < geo.tiles_y(); ++ty)
                        for (int tx = 0; tx < geo.tiles_x(); ++tx) {
                            TileCoverage cov;
                            if (!rasterize_tile(s, pat, geo, fmt, tx, ty, cov)) continue;
                            ASSERT_LE(cov.zmin_key, cov.zmax_key) << what;
                        }
                }
        }
    }
    std::printf("[stress] degenerate setups=%zu ok=%zu degenerate=%zu culled=%zu outside=%zu accepted_samples=%zu "
                "accepted_far_from_exact(>1e-3)=%zu\n",
                setups, results[SetupResult::Ok], results[SetupResult::Degenerate], results[SetupResult::Culled],
                results[SetupResult::OutsideScreen], accepted, wild);
    std::string acc;
    for (auto& kv : accepted_by) acc += " " + kv.first + ":" + std::to_string(kv.second);
    std::printf("[stress]   5D samples accepted per record:%s\n", acc.c_str());
    for (auto& kv : wild_by) std::printf("[stress]   accepted far from exact: %s: %zu\n", kv.first.c_str(), kv.second);
    EXPECT_GT(accepted, 10000u) << "the degenerate set must also produce samples";
}

// BUG (reported, not fixed here): the static integer path snaps to int64 without a
// range check. The front end's guard band (|x|, |y| <= 32 w) keeps it safe -- except for
// a defocused triangle whose circle of confusion rounds to exactly 0 at every vertex
// (all three at w == focus distance): it is clipped against near/far only
// (frontend_core.cpp, kClipDepthPlanes) yet takes the static path. Beyond |x/w| ~ 1e5
// (640 px wide) the edge setup overflows int64 (undefined behaviour) and coverage is
// garbage. Enable once setup_triangle rejects or the front end guard-band clips.
TEST(StressNumerics, StaticSetupSurvivesHugeCoordinates) {
    TileGeometry geo;
    geo.width = 640;
    geo.height = 360;
    geo.spp = 4;
    const SamplePattern pat(4, 1);
    for (float X : {1e4f, 1e6f, 1e7f, 1e9f, 1e12f, 1e20f}) {
        ClipTriangle t;
        t.open[0] = glm::vec4(-X, -X, 0.5f, 1.0f);
        t.open[1] = glm::vec4(X, -X, 0.5f, 1.0f);
        t.open[2] = glm::vec4(0.0f, X, 0.5f, 1.0f);
        for (int i = 0; i < 3; ++i) t.close[i] = t.open[i];
        RenderState st;
        st.cull = CullMode::None;
        t.flags = st.flags();
        TriangleSetup s;
        const SetupResult res = setup_triangle(t, geo, DepthFormat::Float32, s);
        if (res != SetupResult::Ok) continue;  // rejecting is a safe answer
        // Accepted: it covers the whole screen (every sample).
        size_t covered = 0;
        for (int ty = 0; ty < geo.tiles_y(); ++ty)
            for (int tx = 0; tx < geo.tiles_x(); ++tx) {
                TileCoverage cov;
                if (rasterize_tile(s, pat, geo, DepthFormat::Float32, tx, ty, cov)) covered += size_t(cov.covered);
            }
        EXPECT_EQ(covered, size_t(640) * 360 * 4) << "|x/w| = " << X;
    }
}
