// Clipper: output inside every plane, trivial accept untouched, and the
// clipped polygon covers exactly the part of the triangle inside the volume
// (checked on random points by a plain inside test).
#include <gtest/gtest.h>

#include <random>

#include "rtl_models/clipper.h"

using namespace stochz;

namespace {
bool inside_volume(const glm::dvec4& p, double eps) {
    return p.z >= -eps && p.w - p.z >= -eps && kGuardBand * p.w - std::abs(p.x) >= -eps &&
           kGuardBand * p.w - std::abs(p.y) >= -eps;
}
}  // namespace

TEST(Clipper, TrivialAcceptKeepsVertices) {
    glm::dvec4 v[3] = {{0, 0, 0.5, 1}, {0.5, 0, 0.5, 1}, {0, 0.5, 0.2, 1}};
    std::vector<glm::dvec4> out;
    ClipStats st;
    clip_triangle(v, out, st);
    ASSERT_EQ(out.size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(out[i], v[i]);
    EXPECT_EQ(st.trivially_accepted, 1u);
}

TEST(Clipper, NearPlaneCrossingTrianglesAreClippedExactly) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-3, 3), wv(-2, 6);
    int clipped = 0;
    for (int n = 0; n < 2000; ++n) {
        glm::dvec4 v[3];
        for (auto& p : v) {
            double w = wv(rng);
            // D3D projection with near 0.5, far 100: z = a w + b
            double a = 100.0 / 99.5, b = -0.5 * 100.0 / 99.5;
            p = glm::dvec4(u(rng), u(rng), a * w + b, w);
        }
        std::vector<glm::dvec4> out;
        ClipStats st;
        clip_triangle(v, out, st);
        clipped += int(st.clipped);
        for (auto& p : out) ASSERT_TRUE(inside_volume(p, 1e-9));
        // Random points of the original triangle (barycentric in clip space):
        // inside the volume <=> inside some output triangle.
        for (int k = 0; k < 20; ++k) {
            double b1 = std::uniform_real_distribution<double>(0, 1)(rng);
            double b2 = std::uniform_real_distribution<double>(0, 1 - b1)(rng);
            glm::dvec4 p = v[0] + b1 * (v[1] - v[0]) + b2 * (v[2] - v[0]);
            bool in = inside_volume(p, 0);
            if (std::abs(p.z) < 1e-6 || std::abs(p.w - p.z) < 1e-6) continue;  // on a plane: either
            bool found = false;
            for (size_t t = 0; t + 2 < out.size() && !found; t += 3) {
                // Solve p = a + s (b - a) + r (c - a) in the triangle's plane (least squares on 4D).
                glm::dvec4 e1 = out[t + 1] - out[t], e2 = out[t + 2] - out[t], d = p - out[t];
                double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
                double r1 = glm::dot(d, e1), r2 = glm::dot(d, e2);
                double det = a11 * a22 - a12 * a12;
                if (std::abs(det) < 1e-18) continue;
                double s = (r1 * a22 - r2 * a12) / det, r = (a11 * r2 - a12 * r1) / det;
                found = s >= -1e-7 && r >= -1e-7 && s + r <= 1 + 1e-7;
            }
            ASSERT_EQ(found, in) << "triangle " << n;
        }
    }
    EXPECT_GT(clipped, 100);
}
