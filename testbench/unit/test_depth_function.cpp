// Depth-function descriptors against direct long-double interpolation of z/w
// from the vertices at (t, u, v): checks every derivation of Paper III's forms
// numerically (as BRIEF.md asks) on random moving and defocused triangles.
#include <gtest/gtest.h>

#include <random>

#include "rtl_models/depth_function.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {
struct Rig {
    int W = 640, H = 360;
    glm::dmat4 proj = make_perspective_d3d(0.9, 640.0 / 360.0, 0.5, 80.0);
    double R = 0.08, F = 6.0, lens_aspect = 1.0;
    double c0() const { return -proj[0][0] * R; }
    double c1() const { return proj[0][0] * R / F; }
    double xi() const { return lens_aspect * proj[1][1] / proj[0][0]; }
};

// A random view-space triangle moving between t = 0 and t = 1, projected to clip space.
ClipTriangle random_triangle(std::mt19937& rng, const Rig& r, bool motion, bool lens, bool translate_only) {
    std::uniform_real_distribution<double> U(-1, 1);
    ClipTriangle t;
    glm::dvec3 c(U(rng) * 2, U(rng) * 1.2, -4 - 3 * (U(rng) + 1));
    glm::dvec3 shift(U(rng) * 0.4, U(rng) * 0.4, U(rng) * 0.6);
    for (int k = 0; k < 3; ++k) {
        glm::dvec3 p0 = c + glm::dvec3(U(rng), U(rng), U(rng) * 0.5);
        glm::dvec3 p1 = p0;
        if (motion) p1 = p0 + (translate_only ? shift : glm::dvec3(U(rng) * 0.4, U(rng) * 0.4, U(rng) * 0.6));
        glm::dvec4 q0 = r.proj * glm::dvec4(p0, 1), q1 = r.proj * glm::dvec4(p1, 1);
        t.open[k] = glm::vec4(q0);
        t.close[k] = glm::vec4(q1);
        if (translate_only) {  // make fp32 deltas exactly equal
            glm::vec4 d = t.close[0] - t.open[0];
            if (k > 0) t.close[k] = t.open[k] + d;
            t.close[k].z = t.close[k].w * float(-r.proj[2][2]) + float(r.proj[3][2]);
        }
        if (lens) {
            t.coc_open[k] = float(r.c0() + r.c1() * t.open[k].w);
            t.coc_close[k] = float(r.c0() + r.c1() * t.close[k].w);
        }
    }
    return t;
}

void check_kind(DepthFunctionKind kind, bool motion, bool lens, bool translate_only) {
    Rig r;
    DepthGlobals g = make_depth_globals(r.proj, r.c0(), r.c1(), r.xi(), r.W, r.H, DepthFormat::Float32);
    std::mt19937 rng(int(kind) * 7 + 1);
    std::uniform_real_distribution<double> U01(0, 1), U(-1, 1);
    double worst = 0;
    int checked = 0;
    for (int n = 0; n < 300; ++n) {
        ClipTriangle t = random_triangle(rng, r, motion, lens, translate_only);
        if (kind != DepthFunctionKind::Defocus6 && kind != DepthFunctionKind::Defocus8) {
            ASSERT_EQ(choose_depth_function(t, false), kind);
        }
        HomogeneousTriangle h = to_homogeneous(t, r.W, r.H);
        DepthFunction f = make_depth_function(kind, h, g);
        for (int s = 0; s < 20; ++s) {
            double tt = motion ? U01(rng) : 0.0, u = lens ? U(rng) : 0.0, v = lens ? U(rng) : 0.0;
            // A point inside the triangle at (t, u, v): barycentric mix of the sheared vertices.
            double b1 = U01(rng), b2 = U01(rng) * (1 - b1), b0 = 1 - b1 - b2, bb[3] = {b0, b1, b2};
            double X = 0, Y = 0, Wsum = 0;
            for (int k = 0; k < 3; ++k) {
                glm::dvec4 p = glm::dvec4(t.open[k]) + tt * (glm::dvec4(t.close[k]) - glm::dvec4(t.open[k]));
                double c = t.coc_open[k] + tt * (double(t.coc_close[k]) - t.coc_open[k]);
                p.x += c * u;
                p.y += c * r.xi() * v;
                X += bb[k] * p.x; Y += bb[k] * p.y; Wsum += bb[k] * p.w;
            }
            double px = (X / Wsum + 1) * 0.5 * r.W, py = (1 - Y / Wsum) * 0.5 * r.H;
            long double ref = reference_depth(t, g, r.W, r.H, px, py, tt, u, v, false);
            float got = f.eval(float(px), float(py), float(tt), float(u), float(v), g);
            ASSERT_TRUE(std::isfinite(got));
            worst = std::max(worst, double(std::abs((long double)got - ref)));
            ++checked;
        }
    }
    std::printf("[descriptor] %s worst |fp32 - exact| = %.3g over %d samples\n", depth_function_name(kind), worst, checked);
    EXPECT_LT(worst, 2e-5) << depth_function_name(kind);
}
}  // namespace

TEST(DepthFunction, TranslationMatchesDirectInterpolation) { check_kind(DepthFunctionKind::Translation, true, false, true); }
TEST(DepthFunction, VertexMotionMatchesDirectInterpolation) { check_kind(DepthFunctionKind::VertexMotion, true, false, false); }
TEST(DepthFunction, Defocus8MatchesDirectInterpolation) { check_kind(DepthFunctionKind::Defocus8, false, true, false); }
TEST(DepthFunction, Defocus6MatchesDirectInterpolation) { check_kind(DepthFunctionKind::Defocus6, false, true, false); }
TEST(DepthFunction, MotionDefocusMatchesDirectInterpolation) { check_kind(DepthFunctionKind::MotionDefocus, true, true, false); }

TEST(DepthFunction, CoefficientCountsAreThePapers) {
    EXPECT_EQ(depth_function_coefficients(DepthFunctionKind::Translation), 5);
    EXPECT_EQ(depth_function_coefficients(DepthFunctionKind::VertexMotion), 13);
    EXPECT_EQ(depth_function_coefficients(DepthFunctionKind::Defocus8), 8);
    EXPECT_EQ(depth_function_coefficients(DepthFunctionKind::Defocus6), 6);
    EXPECT_EQ(depth_function_coefficients(DepthFunctionKind::MotionDefocus), 18);
}

// Re-basing a descriptor on the 8x8 block of the sample (raster.descriptor_origin=grid8)
// evaluates the same function with far less cancellation: on the same random triangles
// and samples inside them its worst error drops for every form linear in x, y. (The raw
// motion+defocus form is evaluated around the sample already and is not re-based.)
TEST(DepthFunction, Grid8RebasingReducesEvaluationError) {
    Rig r;
    DepthGlobals g = make_depth_globals(r.proj, r.c0(), r.c1(), r.xi(), r.W, r.H, DepthFormat::Float32);
    std::uniform_real_distribution<double> U01(0, 1), U(-1, 1);
    struct K { DepthFunctionKind kind; bool motion, lens, translate; };
    for (K k : {K{DepthFunctionKind::Translation, true, false, true}, K{DepthFunctionKind::VertexMotion, true, false, false},
                K{DepthFunctionKind::Defocus8, false, true, false}, K{DepthFunctionKind::Defocus6, false, true, false}}) {
        std::mt19937 rng(int(k.kind) + 100);
        double worst_screen = 0, worst_grid = 0;
        for (int n = 0; n < 300; ++n) {
            ClipTriangle t = random_triangle(rng, r, k.motion, k.lens, k.translate);
            DepthFunction f = make_depth_function(k.kind, to_homogeneous(t, r.W, r.H), g);
            for (int s = 0; s < 20; ++s) {
                double tt = k.motion ? U01(rng) : 0.0, u = k.lens ? U(rng) : 0.0, v = k.lens ? U(rng) : 0.0;
                // A point inside the triangle at (t, u, v), on the 1/256 grid.
                double b1 = U01(rng), b2 = U01(rng) * (1 - b1), bb[3] = {1 - b1 - b2, b1, b2};
                double X = 0, Y = 0, Ws = 0;
                for (int q = 0; q < 3; ++q) {
                    glm::dvec4 p = glm::dvec4(t.open[q]) + tt * (glm::dvec4(t.close[q]) - glm::dvec4(t.open[q]));
                    double c = t.coc_open[q] + tt * (double(t.coc_close[q]) - t.coc_open[q]);
                    X += bb[q] * (p.x + c * u); Y += bb[q] * (p.y + c * r.xi() * v); Ws += bb[q] * p.w;
                }
                double px = std::round((X / Ws + 1) * 0.5 * r.W * 256) / 256, py = std::round((1 - Y / Ws) * 0.5 * r.H * 256) / 256;
                if (px < 0 || py < 0 || px >= r.W || py >= r.H) continue;
                long double ref = reference_depth(t, g, r.W, r.H, px, py, tt, u, v, false);
                if (!(ref >= 0 && ref <= 1)) continue;
                double bx = std::floor(px / 8) * 8, by = std::floor(py / 8) * 8;
                DepthFunction b = f.rebased(bx, by);
                float a = f.eval(float(px), float(py), float(tt), float(u), float(v), g);
                float c = b.eval(float(px), float(py), float(tt), float(u), float(v), g);  // b subtracts its origin
                worst_screen = std::max(worst_screen, double(std::abs((long double)a - ref)));
                worst_grid = std::max(worst_grid, double(std::abs((long double)c - ref)));
            }
        }
        std::printf("[grid8] %s worst screen %.3g grid8 %.3g\n", depth_function_name(k.kind), worst_screen, worst_grid);
        // Measured: translation 14x, vertex motion 2x, defocus8 40x, defocus6 3.6x smaller.
        EXPECT_LT(worst_grid, worst_screen * 0.75) << depth_function_name(k.kind);
    }
}

// --- The local form (raster.descriptor_origin=local) ------------------------------------

namespace {
// A point inside triangle t at (tt, u, v) on the 1/256 grid (false if off screen).
bool point_inside(std::mt19937& rng, const ClipTriangle& t, const Rig& r, double tt, double u, double v, double& px,
                  double& py) {
    std::uniform_real_distribution<double> U01(0, 1);
    double b1 = U01(rng), b2 = U01(rng) * (1 - b1), bb[3] = {1 - b1 - b2, b1, b2};
    double X = 0, Y = 0, Ws = 0;
    for (int q = 0; q < 3; ++q) {
        glm::dvec4 p = glm::dvec4(t.open[q]) + tt * (glm::dvec4(t.close[q]) - glm::dvec4(t.open[q]));
        double c = t.coc_open[q] + tt * (double(t.coc_close[q]) - t.coc_open[q]);
        X += bb[q] * (p.x + c * u); Y += bb[q] * (p.y + c * r.xi() * v); Ws += bb[q] * p.w;
    }
    px = std::round((X / Ws + 1) * 0.5 * r.W * 256) / 256;
    py = std::round((1 - Y / Ws) * 0.5 * r.H * 256) / 256;
    return px >= 0 && py >= 0 && px < r.W && py < r.H;
}

// A small triangle (about `size` view units) near view-space point c, in a
// plane at most 84 degrees from facing the eye (a mesh's triangles, not the
// edge-on ones of the stress suite), moving by a common `motion` plus, with
// per_vertex, a deformation of a fifth of its size over the shutter.
ClipTriangle small_triangle(std::mt19937& rng, const Rig& r, glm::dvec3 c, double size, double motion, bool lens,
                            bool per_vertex) {
    std::uniform_real_distribution<double> U(-1, 1), U01(0, 1);
    const glm::dvec3 view = glm::normalize(-c);
    glm::dvec3 n;
    do {
        n = glm::normalize(glm::dvec3(U(rng), U(rng), U(rng)));
        if (glm::dot(n, view) < 0) n = -n;
    } while (glm::dot(n, view) < 0.1);
    const glm::dvec3 e1 = glm::normalize(glm::cross(n, glm::dvec3(U(rng), U(rng), U(rng)))), e2 = glm::cross(n, e1);
    ClipTriangle t;
    const glm::dvec3 shift(U(rng) * motion, U(rng) * motion, U(rng) * motion);
    for (int k = 0; k < 3; ++k) {
        const double a = 2.0943951023931953 * k + 0.5 * U(rng), rr = size * (0.5 + 0.5 * U01(rng));
        const glm::dvec3 p0 = c + rr * (std::cos(a) * e1 + std::sin(a) * e2);
        const glm::dvec3 p1 = p0 + shift + (per_vertex ? glm::dvec3(U(rng), U(rng), U(rng)) * (0.2 * size) : glm::dvec3(0.0));
        t.open[k] = glm::vec4(r.proj * glm::dvec4(p0, 1));
        t.close[k] = glm::vec4(r.proj * glm::dvec4(p1, 1));
        if (!per_vertex && motion > 0 && k > 0) {  // exactly equal fp32 motion vectors
            glm::vec4 d = t.close[0] - t.open[0];
            t.close[k] = t.open[k] + d;
            t.close[k].z = t.close[k].w * float(-r.proj[2][2]) + float(r.proj[3][2]);
        }
        if (lens) {
            t.coc_open[k] = float(r.c0() + r.c1() * t.open[k].w);
            t.coc_close[k] = float(r.c0() + r.c1() * t.close[k].w);
        }
    }
    return t;
}

struct LocalKind { DepthFunctionKind kind; bool motion, lens, per_vertex; };
const LocalKind kLocalKinds[] = {{DepthFunctionKind::Translation, true, false, false},
                                 {DepthFunctionKind::VertexMotion, true, false, true},
                                 {DepthFunctionKind::Defocus8, false, true, false},
                                 {DepthFunctionKind::Defocus6, false, true, false},
                                 {DepthFunctionKind::MotionDefocus, true, true, true}};
}  // namespace

// The expansion point is on its documented grids, for every kind and block.
TEST(DepthFunction, LocalExpansionPointsAreOnTheirGrids) {
    Rig r;
    DepthGlobals g = make_depth_globals(r.proj, r.c0(), r.c1(), r.xi(), r.W, r.H, DepthFormat::Unorm24);
    std::mt19937 rng(5);
    int moved_t = 0, moved_lens = 0;
    for (const LocalKind& k : kLocalKinds)
        for (int n = 0; n < 50; ++n) {
            ClipTriangle t = random_triangle(rng, r, k.motion, k.lens, !k.per_vertex);
            const HomogeneousTriangle h = to_homogeneous(t, r.W, r.H);
            const DepthWindows w = make_depth_windows(h, g);
            for (int by = 0; by < r.H; by += 40)
                for (int bx = 0; bx < r.W; bx += 64) {
                    const DepthExpansion e = local_expansion(k.kind, h, g, w, bx, by);
                    ASSERT_EQ(e.x, float(bx));
                    ASSERT_EQ(e.y, float(by));
                    const double t32 = double(e.t) * 32, u8 = double(e.u) * 8, v8 = double(e.v) * 8;
                    ASSERT_TRUE(t32 == std::floor(t32) && t32 >= 0 && t32 <= 31) << e.t;
                    ASSERT_TRUE(u8 == std::floor(u8) && std::abs(u8) <= 8) << e.u;
                    ASSERT_TRUE(v8 == std::floor(v8) && std::abs(v8) <= 8) << e.v;
                    ASSERT_FALSE(e.u == 0.0f && std::signbit(e.u));  // +0 only: a codec stores +0
                    ASSERT_FALSE(e.v == 0.0f && std::signbit(e.v));
                    if (!k.motion) {
                        ASSERT_EQ(e.t, 0.0f);
                    }
                    if (!k.lens) {
                        ASSERT_TRUE(e.u == 0.0f && e.v == 0.0f);
                    }
                    moved_t += e.t != 0.5f && k.motion;
                    moved_lens += e.u != 0.0f && k.lens;
                }
        }
    EXPECT_GT(moved_t, 100);     // the windows do pick other times than the middle
    EXPECT_GT(moved_lens, 50);   // and lens points other than the centre
}

// The local form is the same function: on the random triangles of the checks
// above, expanded at the corner of the sample's block, it matches direct
// interpolation at least as well as the screen form does.
TEST(DepthFunction, LocalFormMatchesDirectInterpolation) {
    Rig r;
    DepthGlobals g = make_depth_globals(r.proj, r.c0(), r.c1(), r.xi(), r.W, r.H, DepthFormat::Float32);
    std::uniform_real_distribution<double> U01(0, 1), U(-1, 1);
    for (const LocalKind& k : kLocalKinds) {
        std::mt19937 rng(int(k.kind) * 13 + 3);
        double worst = 0;
        int checked = 0;
        for (int n = 0; n < 300; ++n) {
            ClipTriangle t = random_triangle(rng, r, k.motion, k.lens, !k.per_vertex);
            const HomogeneousTriangle h = to_homogeneous(t, r.W, r.H);
            const DepthWindows w = make_depth_windows(h, g);
            for (int s = 0; s < 20; ++s) {
                double tt = k.motion ? U01(rng) : 0.0, u = k.lens ? U(rng) : 0.0, v = k.lens ? U(rng) : 0.0, px, py;
                if (!point_inside(rng, t, r, tt, u, v, px, py)) continue;
                const int bx = int(px) & ~7, by = int(py) & ~7;
                const DepthFunction f = make_local_depth_function(k.kind, h, g, local_expansion(k.kind, h, g, w, bx, by));
                long double ref = reference_depth(t, g, r.W, r.H, px, py, tt, u, v, false);
                float got = f.eval(float(px), float(py), float(tt), float(u), float(v), g);
                ASSERT_TRUE(std::isfinite(got));
                worst = std::max(worst, double(std::abs((long double)got - ref)));
                ++checked;
            }
        }
        std::printf("[local] %s worst |fp32 - exact| = %.3g over %d samples\n", depth_function_name(k.kind), worst, checked);
        EXPECT_GT(checked, 3000);
        EXPECT_LT(worst, 2e-5) << depth_function_name(k.kind);
    }
}

// Small triangles far from the screen origin, close to the near plane, moving
// about 20 px or blurred by up to about 12 px: triangles of 0.5-4 px at 300-600 px
// from the origin, in planes up to 84 degrees from facing the eye, deforming by a
// fifth of their size over the shutter. The local form must be at least as
// accurate as the screen form everywhere and keep 99.9% of the samples within
// 4 LSB24 (measured: docs/NUMERICS.md; the steep, deforming vertex-motion tail is
// where the 13-coefficient form still loses bits).
TEST(DepthFunction, LocalFormKeepsSmallFarTrianglesAccurate) {
    Rig r;
    r.W = 1280;
    r.H = 720;
    r.proj = make_perspective_d3d(0.9, double(r.W) / r.H, 0.5, 80.0);
    r.R = 0.03;
    r.F = 3.0;
    DepthGlobals g = make_depth_globals(r.proj, r.c0(), r.c1(), r.xi(), r.W, r.H, DepthFormat::Unorm24);
    std::uniform_real_distribution<double> U01(0, 1), U(-1, 1);
    for (const LocalKind& k : kLocalKinds) {
        std::mt19937 rng(int(k.kind) + 40);
        double worst_screen = 0, worst_local = 0;
        int checked = 0, beyond4_screen = 0, beyond4_local = 0;
        for (int n = 0; n < 400; ++n) {
            // Bottom-right quarter of the frame, 1.5-3 units away (near = 0.5).
            const double z = -(1.5 + 1.5 * U01(rng));
            const glm::dvec3 c(z * -(0.35 + 0.3 * U01(rng)), z * (0.2 + 0.15 * U01(rng)), z);
            ClipTriangle t = small_triangle(rng, r, c, 0.001 + 0.004 * U01(rng), k.motion ? 0.03 : 0.0, k.lens, k.per_vertex);
            const HomogeneousTriangle h = to_homogeneous(t, r.W, r.H);
            const DepthFunction screen = make_depth_function(k.kind, h, g);
            const DepthWindows w = make_depth_windows(h, g);
            for (int s = 0; s < 20; ++s) {
                double tt = k.motion ? U01(rng) : 0.0, u = k.lens ? U(rng) : 0.0, v = k.lens ? U(rng) : 0.0, px, py;
                if (!point_inside(rng, t, r, tt, u, v, px, py)) continue;
                const long double ref = reference_depth(t, g, r.W, r.H, px, py, tt, u, v, false);
                if (!(ref >= 0 && ref <= 1)) continue;
                const int bx = int(px) & ~7, by = int(py) & ~7;
                const DepthFunction f = make_local_depth_function(k.kind, h, g, local_expansion(k.kind, h, g, w, bx, by));
                const float a = screen.eval(float(px), float(py), float(tt), float(u), float(v), g);
                const float b = f.eval(float(px), float(py), float(tt), float(u), float(v), g);
                const double ea = double(std::abs((long double)a - ref)) * 16777215.0;
                const double eb = double(std::abs((long double)b - ref)) * 16777215.0;
                worst_screen = std::max(worst_screen, ea);
                worst_local = std::max(worst_local, eb);
                beyond4_screen += ea > 4.0;
                beyond4_local += eb > 4.0;
                ++checked;
            }
        }
        std::printf("[local] small far %s: screen worst %.1f, %d beyond 4 LSB24; local worst %.2f, %d beyond; %d samples\n",
                    depth_function_name(k.kind), worst_screen, beyond4_screen, worst_local, beyond4_local, checked);
        EXPECT_GT(checked, 4000);
        EXPECT_LE(worst_local, worst_screen) << depth_function_name(k.kind);
        EXPECT_LE(beyond4_local, beyond4_screen) << depth_function_name(k.kind);
        EXPECT_LE(beyond4_local, checked / 1000) << depth_function_name(k.kind);
    }
}
