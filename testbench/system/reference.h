// Brute-force reference of the whole depth pipeline, written plainly: for
// every triangle in API order, for every sample in its bounding box, an
// integer edge test (snapped vertices, top-left rule), the triangle's fp32
// depth function, the compare function and the write. No tiles, no HiZ, no
// caches, no SystemC. It shares only the definitions a hardware spec would:
// the depth format encoding and the fp32 depth-plane descriptor, and (with
// per-draw shader state) the shader program's discard and depth-output
// functions of rtl_models/shader_core.h, applied per sample exactly where the
// API puts them: a discarded sample never reaches the depth test, a depth
// output replaces the interpolated depth before it.
#pragma once
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "rtl_models/depth_format.h"
#include "rtl_models/depth_plane.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/render_state.h"
#include "rtl_models/sample_pattern.h"
#include "rtl_models/shader_core.h"
#include "rtl_models/triangle.h"

namespace stochz_ref {

using namespace stochz;

struct RefTriangle {
    bool visible = false;  // passes culling and has area
    long long X[3], Y[3];  // snapped, 1/256 px
    DepthPlane plane;
    RenderState state;
    double sx[3], sy[3], v[3];  // snapped positions (px) and exact per-vertex values
};

inline RefTriangle ref_setup(const ClipTriangle& t, int W, int H, DepthFormat f) {
    RefTriangle r;
    r.state = RenderState::from_flags(t.flags);
    for (int i = 0; i < 3; ++i) {
        const glm::vec4& p = t.open[i];
        double w = p.w;
        double sx = (p.x / w + 1.0) * 0.5 * W, sy = (1.0 - p.y / w) * 0.5 * H;
        r.X[i] = std::llround(sx * 256.0);
        r.Y[i] = std::llround(sy * 256.0);
        r.sx[i] = r.X[i] / 256.0;
        r.sy[i] = r.Y[i] / 256.0;
        r.v[i] = is_complementary(f) ? (w - p.z) / w : p.z / w;
    }
    // Facing: det of (x, y, w), positive = front (CONTRACT.md).
    const glm::vec4 &a = t.open[0], &b = t.open[1], &c = t.open[2];
    double det = double(a.x) * (double(b.y) * c.w - double(b.w) * c.y) -
                 double(a.y) * (double(b.x) * c.w - double(b.w) * c.x) +
                 double(a.w) * (double(b.x) * c.y - double(b.y) * c.x);
    if (det == 0) return r;
    if (r.state.cull == CullMode::Back && det < 0) return r;
    if (r.state.cull == CullMode::Front && det > 0) return r;
    long long area = (r.X[1] - r.X[0]) * (r.Y[2] - r.Y[0]) - (r.X[2] - r.X[0]) * (r.Y[1] - r.Y[0]);
    if (area == 0) return r;
    double cx = std::round(std::clamp((r.sx[0] + r.sx[1] + r.sx[2]) / 3.0, 0.0, double(W)) * 256.0) / 256.0;
    double cy = std::round(std::clamp((r.sy[0] + r.sy[1] + r.sy[2]) / 3.0, 0.0, double(H)) * 256.0) / 256.0;
    r.plane = make_depth_plane(r.sx, r.sy, r.v, cx, cy);
    r.visible = true;
    return r;
}

// Is the sample at (X, Y) (1/256 px) inside? Edge k from vertex i to j.
inline bool ref_inside(const RefTriangle& r, long long X, long long Y) {
    long long area = (r.X[1] - r.X[0]) * (r.Y[2] - r.Y[0]) - (r.X[2] - r.X[0]) * (r.Y[1] - r.Y[0]);
    for (int k = 0; k < 3; ++k) {
        int i = (k + 1) % 3, j = (k + 2) % 3;
        long long ex = r.X[j] - r.X[i], ey = r.Y[j] - r.Y[i];
        long long e = ex * (Y - r.Y[i]) - ey * (X - r.X[i]);
        if (area < 0) { e = -e; ex = -ex; ey = -ey; }
        // Inside half-plane: e > 0; on the edge only for top or left edges
        // (y down: a left edge has the interior to its right, dE/dx = -ey > 0;
        // a top edge is horizontal with the interior below, dE/dy = ex > 0).
        if (e < 0) return false;
        if (e == 0 && !(-ey > 0 || (ey == 0 && ex > 0))) return false;
    }
    return true;
}

struct RefResult {
    std::vector<uint32_t> depth;        // depth.bin order
    double max_err_lsb = 0;             // stored written value vs exact, in LSBs of the format
    double max_eval_err_lsb = 0;        // fp32 descriptor vs exact, before quantisation
    uint64_t samples_written = 0;
    // Fragment shader work by the API's definition: early-Z draws shade the
    // samples that pass the depth test, late-Z draws every covered sample.
    uint64_t shaded_early_z = 0, covered_late_z = 0, discarded = 0;
};

// visit(triangle index, px, py, sample, passes) is called for every covered sample that reaches
// the depth test (not discarded), before the write (for the HiZ decision checker); may be empty.
using SampleVisitor = std::function<void(size_t, int, int, int, bool, const std::vector<uint32_t>&)>;

// globals: the frame's depth-function constants, for moving/defocused
// triangles. Those are tested per sample with the rasterizer's own 5D
// sample test (stochastic_sample: coverage, facing and depth clip at the
// sample's t, u, v) over the setup's conservative bounds (a whole-screen loop
// takes hours on the larger scenes); what this checks for them is the
// pipeline around it (tiles, bounds, HiZ, caches, codec, order). Their
// independent check is the ray caster (test_raycast_reference.cpp).
inline RefResult reference_depth(const std::vector<ClipTriangle>& tris, int W, int H, int spp, uint64_t seed,
                                 DepthFormat f, const SampleVisitor& visit = {},
                                 const DepthGlobals* globals = nullptr, bool defocus6 = false,
                                 const std::vector<ShaderState>* shaders = nullptr) {
    SamplePattern pat(spp, seed);
    RefResult res;
    res.depth.assign(size_t(W) * H * spp, clear_word(f));
    TileGeometry full;
    full.width = W; full.height = H; full.spp = spp;
    const ShaderState plain;
    // The shader between coverage and the depth test: false = discarded; w may be replaced.
    auto shade = [&](const ShaderState& sh, uint32_t draw, int px, int py, int s, uint32_t& w) {
        if (!sh.early_z()) ++res.covered_late_z;
        if (sh.may_discard() && shader_discards(sh, draw, px, py, s, pat)) {
            ++res.discarded;
            return false;
        }
        if (sh.depth_output) w = shader_depth_output(sh, f, w, draw, px, py, s);
        return true;
    };
    for (size_t ti = 0; ti < tris.size(); ++ti) {
        const uint32_t draw = tris[ti].draw;
        const ShaderState& sh = shaders && draw < shaders->size() ? (*shaders)[draw] : plain;
        if (!tris[ti].is_static()) {
            if (!globals) continue;
            TriangleSetup st;
            if (setup_triangle(tris[ti], full, f, st, globals, defocus6) != SetupResult::Ok) continue;
            for (int py = st.py0; py <= st.py1; ++py)
                for (int px = st.px0; px <= st.px1; ++px)
                    for (int s = 0; s < spp; ++s) {
                        uint32_t w;
                        if (!stochastic_sample(st, pat, f, px, py, s, w)) continue;
                        if (!shade(sh, draw, px, py, s, w)) continue;
                        size_t idx = (size_t(py) * W + px) * spp + s;
                        bool pass = depth_compare(st.state.compare, depth_key(f, w), depth_key(f, res.depth[idx]));
                        if (pass && sh.early_z()) ++res.shaded_early_z;
                        if (visit) visit(ti, px, py, s, pass, res.depth);
                        if (!pass || !st.state.depth_write) continue;
                        res.depth[idx] = w;
                        ++res.samples_written;
                    }
            continue;
        }
        RefTriangle r = ref_setup(tris[ti], W, H, f);
        if (!r.visible) continue;
        long long minX = std::min({r.X[0], r.X[1], r.X[2]}), maxX = std::max({r.X[0], r.X[1], r.X[2]});
        long long minY = std::min({r.Y[0], r.Y[1], r.Y[2]}), maxY = std::max({r.Y[0], r.Y[1], r.Y[2]});
        int px0 = int(std::max(0LL, minX >> 8)), px1 = int(std::min<long long>(W - 1, maxX >> 8));
        int py0 = int(std::max(0LL, minY >> 8)), py1 = int(std::min<long long>(H - 1, maxY >> 8));
        double area = (r.sx[1] - r.sx[0]) * (r.sy[2] - r.sy[0]) - (r.sx[2] - r.sx[0]) * (r.sy[1] - r.sy[0]);
        for (int py = py0; py <= py1; ++py)
            for (int px = px0; px <= px1; ++px)
                for (int s = 0; s < spp; ++s) {
                    long long X = px * 256LL + pat.sub_x(s), Y = py * 256LL + pat.sub_y(s);
                    if (!ref_inside(r, X, Y)) continue;
                    float x = float(X) / 256.0f, y = float(Y) / 256.0f;
                    float v = r.plane.eval(x, y);
                    uint32_t w = encode_depth(f, v);
                    if (!shade(sh, draw, px, py, s, w)) continue;
                    size_t idx = (size_t(py) * W + px) * spp + s;
                    bool pass = depth_compare(r.state.compare, depth_key(f, w), depth_key(f, res.depth[idx]));
                    if (pass && sh.early_z()) ++res.shaded_early_z;
                    if (visit) visit(ti, px, py, s, pass, res.depth);
                    if (!pass || !r.state.depth_write) continue;
                    res.depth[idx] = w;
                    ++res.samples_written;
                    if (sh.depth_output) continue;  // the error bounds below are about interpolation
                    // Exact value of the (snapped) triangle at the sample, in double.
                    double b1 = ((x - r.sx[0]) * (r.sy[2] - r.sy[0]) - (r.sx[2] - r.sx[0]) * (y - r.sy[0])) / area;
                    double b2 = ((r.sx[1] - r.sx[0]) * (y - r.sy[0]) - (x - r.sx[0]) * (r.sy[1] - r.sy[0])) / area;
                    double exact_v = r.v[0] + b1 * (r.v[1] - r.v[0]) + b2 * (r.v[2] - r.v[0]);
                    exact_v = std::clamp(exact_v, 0.0, 1.0);
                    double exact_d = is_complementary(f) ? 1.0 - exact_v : exact_v;
                    double lsb = lsb_at(f, exact_d);
                    res.max_err_lsb = std::max(res.max_err_lsb, std::abs(decode_depth(f, w) - exact_d) / lsb);
                    double vd = std::clamp(double(v), 0.0, 1.0);
                    res.max_eval_err_lsb = std::max(res.max_eval_err_lsb, std::abs(vd - exact_v) / lsb);
                }
    }
    return res;
}

}  // namespace stochz_ref
