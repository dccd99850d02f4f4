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
                float c = b.eval(float(px - bx), float(py - by), float(tt), float(u), float(v), g);
                worst_screen = std::max(worst_screen, double(std::abs((long double)a - ref)));
                worst_grid = std::max(worst_grid, double(std::abs((long double)c - ref)));
            }
        }
        std::printf("[grid8] %s worst screen %.3g grid8 %.3g\n", depth_function_name(k.kind), worst_screen, worst_grid);
        // Measured: translation 14x, vertex motion 2x, defocus8 40x, defocus6 3.6x smaller.
        EXPECT_LT(worst_grid, worst_screen * 0.75) << depth_function_name(k.kind);
    }
}
