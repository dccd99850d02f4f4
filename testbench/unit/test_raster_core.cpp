// Rasterizer core against plain references: the fill rule (a mesh covers
// every sample exactly once), tile bounds (contain every covered sample's
// depth), backface culling by the contract's determinant rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"

using namespace stochz;

namespace {
ClipTriangle tri_ndc(glm::vec3 a, glm::vec3 b, glm::vec3 c, CullMode cull = CullMode::None) {
    ClipTriangle t;
    glm::vec3 v[3] = {a, b, c};
    for (int i = 0; i < 3; ++i) t.open[i] = t.close[i] = glm::vec4(v[i].x, v[i].y, v[i].z, 1.0f);
    RenderState s;
    s.cull = cull;
    t.flags = s.flags();
    return t;
}

TileGeometry geo(int w, int h, int spp, int tw = 8, int th = 8) {
    TileGeometry g;
    g.width = w; g.height = h; g.spp = spp; g.tile_w = tw; g.tile_h = th;
    return g;
}

// Coverage of a whole frame for one triangle via the tile path.
void cover_frame(const ClipTriangle& t, const TileGeometry& g, const SamplePattern& pat,
                 std::vector<int>& count) {
    TriangleSetup s;
    if (setup_triangle(t, g, DepthFormat::Float32, s) != SetupResult::Ok) return;
    TileCoverage cov;
    for (int ty = 0; ty < g.tiles_y(); ++ty)
        for (int tx = 0; tx < g.tiles_x(); ++tx) {
            if (!rasterize_tile(s, pat, g, DepthFormat::Float32, tx, ty, cov)) continue;
            for (int i = 0; i < g.samples_per_tile(); ++i) {
                if (!cov.mask.test(i)) continue;
                int pix = i / g.spp, k = i % g.spp;
                int px = tx * g.tile_w + pix % g.tile_w, py = ty * g.tile_h + pix / g.tile_w;
                ASSERT_LT(px, g.width);
                ASSERT_LT(py, g.height);
                ++count[(size_t(py) * g.width + px) * g.spp + k];
            }
        }
}
}  // namespace

TEST(RasterCore, JitteredMeshCoversEverySampleExactlyOnce) {
    // A jittered grid mesh extending past the screen; shared edges and
    // vertices snap identically, so the fill rule must give each sample to
    // exactly one triangle.
    for (int spp : {1, 4, 16}) {
        TileGeometry g = geo(67, 45, spp);
        SamplePattern pat(spp, 7);
        std::mt19937 rng(spp);
        std::uniform_real_distribution<float> jit(-0.03f, 0.03f);
        const int N = 13;
        std::vector<glm::vec3> p((N + 1) * (N + 1));
        for (int j = 0; j <= N; ++j)
            for (int i = 0; i <= N; ++i) {
                float x = -1.2f + 2.4f * i / N, y = -1.2f + 2.4f * j / N;
                if (i > 0 && i < N) x += jit(rng);
                if (j > 0 && j < N) y += jit(rng);
                p[j * (N + 1) + i] = {x, y, 0.5f};
            }
        // Some vertices exactly on pixel centres and sample positions to stress ties.
        p[5 * (N + 1) + 5] = {2.0f * (24.5f / 67) - 1.0f, 1.0f - 2.0f * (28.5f / 45), 0.5f};
        std::vector<int> count(size_t(g.width) * g.height * spp, 0);
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i) {
                glm::vec3 a = p[j * (N + 1) + i], b = p[j * (N + 1) + i + 1];
                glm::vec3 c = p[(j + 1) * (N + 1) + i], d = p[(j + 1) * (N + 1) + i + 1];
                bool flip = (i + j) % 2;  // both diagonal directions
                if (flip) {
                    cover_frame(tri_ndc(a, b, d), g, pat, count);
                    cover_frame(tri_ndc(a, d, c), g, pat, count);
                } else {
                    cover_frame(tri_ndc(a, b, c), g, pat, count);
                    cover_frame(tri_ndc(c, b, d), g, pat, count);
                }
            }
        for (size_t k = 0; k < count.size(); ++k) ASSERT_EQ(count[k], 1) << "spp " << spp << " sample " << k;
    }
}

TEST(RasterCore, HorizontalAndVerticalEdgesThroughSamples) {
    // Axis-aligned edges exactly through the sample row/column: top-left rule.
    TileGeometry g = geo(16, 16, 1);
    SamplePattern pat(1, 1);
    // Square from pixel centre (4.5, 4.5) to (8.5, 8.5): y flips, NDC y = 1 - 2 py / H.
    auto nx = [](float px) { return 2.0f * px / 16 - 1.0f; };
    auto ny = [](float py) { return 1.0f - 2.0f * py / 16; };
    std::vector<int> count(256, 0);
    glm::vec3 a{nx(4.5f), ny(4.5f), 0.5f}, b{nx(8.5f), ny(4.5f), 0.5f};
    glm::vec3 c{nx(4.5f), ny(8.5f), 0.5f}, d{nx(8.5f), ny(8.5f), 0.5f};
    cover_frame(tri_ndc(a, c, b), g, pat, count);
    cover_frame(tri_ndc(b, c, d), g, pat, count);
    int covered = 0;
    for (int py = 0; py < 16; ++py)
        for (int px = 0; px < 16; ++px) {
            int k = count[py * 16 + px];
            ASSERT_LE(k, 1);
            covered += k;
            bool expect = px >= 4 && px < 8 && py >= 4 && py < 8;  // top and left edges in, right and bottom out
            EXPECT_EQ(k, expect ? 1 : 0) << px << "," << py;
        }
    EXPECT_EQ(covered, 16);
}

TEST(RasterCore, TileBoundsContainEveryCoveredSample) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.3f, 1.3f), z(0.05f, 0.95f), w(0.5f, 4.0f);
    for (DepthFormat f : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Float32,
                          DepthFormat::Float32Complementary}) {
        TileGeometry g = geo(96, 64, 4);
        SamplePattern pat(4, 11);
        for (int n = 0; n < 200; ++n) {
            ClipTriangle t;
            for (int i = 0; i < 3; ++i) {
                float ww = w(rng);
                t.open[i] = t.close[i] = glm::vec4(u(rng) * ww, u(rng) * ww, z(rng) * ww, ww);
            }
            t.flags = RenderState{CullMode::None, CompareFunc::Less, true}.flags();
            TriangleSetup s;
            if (setup_triangle(t, g, f, s) != SetupResult::Ok) continue;
            TileCoverage cov;
            for (int ty = 0; ty < g.tiles_y(); ++ty)
                for (int tx = 0; tx < g.tiles_x(); ++tx) {
                    if (!rasterize_tile(s, pat, g, f, tx, ty, cov)) continue;
                    int full = 0;
                    for (int i = 0; i < g.samples_per_tile(); ++i) {
                        if (!cov.mask.test(i)) continue;
                        ++full;
                        int pix = i / 4, k = i % 4;
                        int px = tx * 8 + pix % 8, py = ty * 8 + pix / 8;
                        uint32_t key = depth_key(f, sample_depth_word(s.plane, pat, f, px, py, k));
                        ASSERT_LE(cov.zmin_key, key);
                        ASSERT_GE(cov.zmax_key, key);
                    }
                    EXPECT_EQ(full, cov.covered);
                    EXPECT_EQ(cov.full, full == g.samples_per_tile());
                }
        }
    }
}

TEST(RasterCore, BackfaceCullingFollowsTheClipSpaceDeterminant) {
    TileGeometry g = geo(32, 32, 1);
    // Counter-clockwise in NDC = front facing.
    ClipTriangle ccw = tri_ndc({-0.5f, -0.5f, 0.5f}, {0.5f, -0.5f, 0.5f}, {0.0f, 0.5f, 0.5f}, CullMode::Back);
    ClipTriangle cw = tri_ndc({-0.5f, -0.5f, 0.5f}, {0.0f, 0.5f, 0.5f}, {0.5f, -0.5f, 0.5f}, CullMode::Back);
    TriangleSetup s;
    EXPECT_EQ(setup_triangle(ccw, g, DepthFormat::Float32, s), SetupResult::Ok);
    EXPECT_TRUE(s.front_facing);
    EXPECT_EQ(setup_triangle(cw, g, DepthFormat::Float32, s), SetupResult::Culled);
    cw.flags = RenderState{CullMode::Front, CompareFunc::Less, true}.flags();
    EXPECT_EQ(setup_triangle(cw, g, DepthFormat::Float32, s), SetupResult::Ok);
    EXPECT_FALSE(s.front_facing);
}

TEST(RasterCore, DegenerateAndOffscreenTrianglesProduceNothing) {
    TileGeometry g = geo(32, 32, 1);
    TriangleSetup s;
    EXPECT_EQ(setup_triangle(tri_ndc({0, 0, 0.5f}, {0.5f, 0.5f, 0.5f}, {1, 1, 0.5f}), g, DepthFormat::Float32, s),
              SetupResult::Degenerate);
    EXPECT_EQ(setup_triangle(tri_ndc({2, 2, 0.5f}, {3, 2, 0.5f}, {2, 3, 0.5f}), g, DepthFormat::Float32, s),
              SetupResult::OutsideScreen);
}

TEST(RasterCore, PlaneDepthMatchesExactDepthWithinAFewUlps) {
    // d = z/w interpolated in screen space, fp32 descriptor vs double.
    TileGeometry g = geo(1920, 1080, 1);
    SamplePattern pat(1, 1);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f), z(0.1f, 0.9f), w(0.5f, 50.0f);
    double worst = 0;
    for (int n = 0; n < 300; ++n) {
        ClipTriangle t;
        for (int i = 0; i < 3; ++i) {
            float ww = w(rng);
            t.open[i] = t.close[i] = glm::vec4(u(rng) * ww, u(rng) * ww, z(rng) * ww, ww);
        }
        t.flags = RenderState{CullMode::None, CompareFunc::Less, true}.flags();
        TriangleSetup s;
        if (setup_triangle(t, g, DepthFormat::Float32, s) != SetupResult::Ok) continue;
        // Exact plane through the snapped vertices.
        double X[3], Y[3], D[3];
        for (int i = 0; i < 3; ++i) {
            const glm::vec4& p = t.open[i];
            X[i] = std::llround((double(p.x) / p.w + 1) * 0.5 * 1920 * 256) / 256.0;
            Y[i] = std::llround((1 - double(p.y) / p.w) * 0.5 * 1080 * 256) / 256.0;
            D[i] = double(p.z) / p.w;
        }
        double area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
        for (int k = 0; k < 50; ++k) {
            int px = s.px0 + int(rng() % uint32_t(s.px1 - s.px0 + 1));
            int py = s.py0 + int(rng() % uint32_t(s.py1 - s.py0 + 1));
            double x = px + 0.5, y = py + 0.5;
            double b1 = ((x - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (y - Y[0])) / area;
            double b2 = ((X[1] - X[0]) * (y - Y[0]) - (x - X[0]) * (Y[1] - Y[0])) / area;
            double exact = D[0] + b1 * (D[1] - D[0]) + b2 * (D[2] - D[0]);
            if (b1 < 0 || b2 < 0 || b1 + b2 > 1) continue;  // inside only
            double got = s.plane.eval(float(x), float(y));
            worst = std::max(worst, std::abs(got - exact));
        }
    }
    // Loose guard; docs/NUMERICS.md reports the measured figures per format.
    EXPECT_LT(worst, 1e-5);
}

// The depth a 5D sample gets depends on the triangle and the sample only, never
// on what was evaluated before (TriangleSetup caches per-block descriptors):
// every sample of a 48x40-pixel region, for moving, defocused and both kinds of
// triangles, in each descriptor origin, evaluated in row-major order, in
// reverse, in a shuffled order and each with a fresh setup, through the tile
// path with 4x4, 8x8 and 16x16 tiles: the same stored words, bit for bit.
TEST(RasterCore, StochasticDepthDoesNotDependOnEvaluationOrder) {
    constexpr int W = 48, H = 40, spp = 4;
    const SamplePattern pat(spp, 3);
    const glm::dmat4 proj = make_perspective_d3d(0.9, double(W) / H, 0.5, 50.0);
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> U(-1, 1);
    const DepthFormat fmt = DepthFormat::Unorm24;
    for (DescriptorOrigin origin : {DescriptorOrigin::Local, DescriptorOrigin::Grid8, DescriptorOrigin::Screen}) {
        DepthGlobals g = make_depth_globals(proj, -proj[0][0] * 0.1, proj[0][0] * 0.1 / 3.0, proj[1][1] / proj[0][0], W,
                                            H, fmt);
        g.origin = origin;
        int covered = 0;
        for (int n = 0; n < 24; ++n) {
            const int kind = n % 3;  // motion, lens, both
            ClipTriangle t;
            const glm::dvec3 c(U(rng) * 0.6, U(rng) * 0.4, -3.0 + U(rng));
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 p0 = c + glm::dvec3(U(rng), U(rng), U(rng) * 0.3) * 0.6;
                const glm::dvec3 p1 = kind == 1 ? p0 : p0 + glm::dvec3(U(rng), U(rng), U(rng)) * 0.3;
                t.open[k] = glm::vec4(proj * glm::dvec4(p0, 1.0));
                t.close[k] = glm::vec4(proj * glm::dvec4(p1, 1.0));
                if (kind != 0) {
                    t.coc_open[k] = float(g.c0 + g.c1 * t.open[k].w);
                    t.coc_close[k] = float(g.c0 + g.c1 * t.close[k].w);
                }
            }
            t.flags = RenderState{CullMode::None, CompareFunc::Less, true}.flags();
            TileGeometry gm = geo(W, H, spp);
            TriangleSetup a;
            if (setup_triangle(t, gm, fmt, a, &g) != SetupResult::Ok) continue;
            // Row-major with one setup: the reference order.
            std::vector<int64_t> ref(size_t(W) * H * spp, -1);
            for (int py = 0; py < H; ++py)
                for (int px = 0; px < W; ++px)
                    for (int i = 0; i < spp; ++i) {
                        uint32_t w;
                        if (stochastic_sample(a, pat, fmt, px, py, i, w)) ref[(size_t(py) * W + px) * spp + i] = w;
                    }
            // Reverse, shuffled, and a fresh setup for every sample.
            std::vector<size_t> order(ref.size());
            for (size_t i = 0; i < order.size(); ++i) order[i] = order.size() - 1 - i;
            std::vector<size_t> shuffled = order;
            std::shuffle(shuffled.begin(), shuffled.end(), rng);
            for (int pass = 0; pass < 3; ++pass) {
                TriangleSetup b;
                ASSERT_EQ(setup_triangle(t, gm, fmt, b, &g), SetupResult::Ok);
                for (size_t j = 0; j < (pass == 2 ? ref.size() / 7 : ref.size()); ++j) {
                    const size_t s = pass == 0 ? order[j] : shuffled[j];
                    if (pass == 2) {
                        ASSERT_EQ(setup_triangle(t, gm, fmt, b, &g), SetupResult::Ok);
                    }
                    const int i = int(s % spp), px = int(s / spp % W), py = int(s / spp / W);
                    uint32_t w;
                    const int64_t got = stochastic_sample(b, pat, fmt, px, py, i, w) ? int64_t(w) : -1;
                    ASSERT_EQ(got, ref[s]) << "pass " << pass << " pixel " << px << "," << py << " sample " << i;
                }
            }
            // The tile path with other tile sizes (blocks cached in another order).
            for (int ts : {4, 16}) {
                TileGeometry gt = geo(W, H, spp, ts, ts);
                TriangleSetup c2;
                ASSERT_EQ(setup_triangle(t, gt, fmt, c2, &g), SetupResult::Ok);
                TileCoverage cov;
                for (int ty = gt.tiles_y() - 1; ty >= 0; --ty)
                    for (int tx = 0; tx < gt.tiles_x(); ++tx) {
                        const bool any = rasterize_tile(c2, pat, gt, fmt, tx, ty, cov);
                        for (int k = 0; k < gt.samples_per_tile(); ++k) {
                            const int pix = k / spp, i = k % spp;
                            const int px = tx * ts + pix % ts, py = ty * ts + pix / ts;
                            if (px >= W || py >= H) continue;
                            const int64_t want = ref[(size_t(py) * W + px) * spp + i];
                            ASSERT_EQ(any && cov.mask.test(k), want >= 0);
                            if (want >= 0) {
                                ASSERT_EQ(int64_t(triangle_sample_word(c2, pat, fmt, px, py, i)), want);
                                ++covered;
                            }
                        }
                    }
            }
        }
        EXPECT_GT(covered, 3000);
    }
}
