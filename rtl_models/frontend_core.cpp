#include "frontend_core.h"

#include <cmath>

namespace stochz {

LensCoefficients lens_coefficients(const Camera& cam) {
    LensCoefficients l;
    const double P00 = cam.proj[0][0], P11 = cam.proj[1][1];
    l.xi = cam.lens.aspect * P11 / P00;
    if (cam.lens.defocus() && cam.lens.focus_distance > 0.0) {
        l.c0 = -P00 * cam.lens.aperture_radius;
        l.c1 = P00 * cam.lens.aperture_radius / cam.lens.focus_distance;
    }
    return l;
}

DepthGlobals scene_depth_globals(const Scene& scene, DepthFormat fmt) {
    LensCoefficients l = lens_coefficients(scene.camera);
    return make_depth_globals(scene.camera.proj, l.c0, l.c1, l.xi, scene.width, scene.height, fmt);
}

void transform_and_clip_draw(const Scene& scene, size_t draw_index, std::vector<ClipTriangle>& out,
                             FrontEndStats& st) {
    const Draw& d = scene.draws[draw_index];
    const Camera& cam = scene.camera;
    const glm::dmat4 mvp = cam.proj * cam.view * d.model;
    const bool moving = cam.moving || d.moving();
    const glm::dmat4 mvp_close = cam.proj * (cam.moving ? cam.view_close : cam.view) * (d.rigid_motion ? d.model_close : d.model);
    const Mesh& m = *d.mesh;
    const Mesh& mc = d.mesh_close ? *d.mesh_close : m;
    std::vector<glm::dvec4> clip(m.positions.size()), clip_close;
    for (size_t i = 0; i < m.positions.size(); ++i) clip[i] = mvp * glm::dvec4(m.positions[i], 1.0);
    if (moving) {
        clip_close.resize(m.positions.size());
        for (size_t i = 0; i < m.positions.size(); ++i) clip_close[i] = mvp_close * glm::dvec4(mc.positions[i], 1.0);
    }
    const LensCoefficients lens = lens_coefficients(cam);
    const bool defocus = lens.c0 != 0.0 || lens.c1 != 0.0;
    auto coc = [&](double w) { return float(lens.c0 + lens.c1 * w); };
    const uint32_t flags = d.state.flags();
    std::vector<glm::dvec4> poly;
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const uint32_t idx[3] = {m.indices[t], m.indices[t + 1], m.indices[t + 2]};
        glm::dvec4 v[3] = {clip[idx[0]], clip[idx[1]], clip[idx[2]]};
        glm::dvec4 vc[3] = {v[0], v[1], v[2]};
        if (moving)
            for (int i = 0; i < 3; ++i) vc[i] = clip_close[idx[i]];
        bool finite = true;
        for (int i = 0; i < 3; ++i)
            for (int c = 0; c < 4; ++c) finite = finite && std::isfinite(v[i][c]) && std::isfinite(vc[i][c]);
        if (!finite) { ++st.non_finite; continue; }
        // This triangle moves if its fp32 record would differ between open and close.
        bool tri_moves = false;
        for (int i = 0; i < 3; ++i) tri_moves = tri_moves || glm::vec4(v[i]) != glm::vec4(vc[i]);
        if (tri_moves) {
            // A moving triangle cannot be clipped once for the whole shutter; it
            // goes unclipped and the rasterizer clips per sample (d in [0, 1]).
            bool all_near = true, all_far = true;
            for (int i = 0; i < 3; ++i) {
                all_near = all_near && v[i].z < 0.0 && vc[i].z < 0.0;
                all_far = all_far && v[i].z > v[i].w && vc[i].z > vc[i].w;
            }
            if (all_near || all_far) { ++st.moving_rejected; continue; }
            ClipTriangle ct;
            for (int i = 0; i < 3; ++i) {
                ct.open[i] = glm::vec4(v[i]);
                ct.close[i] = glm::vec4(vc[i]);
                if (defocus) {
                    ct.coc_open[i] = coc(ct.open[i].w);
                    ct.coc_close[i] = coc(ct.close[i].w);
                }
            }
            ct.draw = uint32_t(draw_index);
            ct.flags = flags;
            ++st.moving;
            if (defocus) ++st.defocused;
            out.push_back(ct);
            continue;
        }
        poly.clear();
        // The integer static path needs the guard band; a defocused triangle
        // is clipped against near and far only (z and w are not sheared).
        clip_triangle(v, poly, st.clip, defocus ? kClipDepthPlanes : kClipAllPlanes);
        for (size_t k = 0; k + 2 < poly.size(); k += 3) {
            ClipTriangle ct;
            for (int i = 0; i < 3; ++i) {
                ct.open[i] = glm::vec4(poly[k + i]);
                // Rounding may push a clipped vertex a hair outside 0 <= z <= w; per-sample
                // depth is clamped to [0, 1] in any case.
                ct.close[i] = ct.open[i];
                if (defocus) ct.coc_open[i] = ct.coc_close[i] = coc(ct.open[i].w);
            }
            ct.draw = uint32_t(draw_index);
            ct.flags = flags;
            if (defocus && ct.is_static()) {
                // All three vertices in the focus plane (circle of confusion 0):
                // the triangle takes the integer static path, which needs the
                // guard band too.
                glm::dvec4 sub[3] = {poly[k], poly[k + 1], poly[k + 2]};
                std::vector<glm::dvec4> guarded;
                ClipStats gs;
                clip_triangle(sub, guarded, gs, kClipAllPlanes);
                for (size_t q = 0; q + 2 < guarded.size(); q += 3) {
                    ClipTriangle gt = ct;
                    for (int i = 0; i < 3; ++i) {
                        gt.open[i] = gt.close[i] = glm::vec4(guarded[q + i]);
                        gt.coc_open[i] = gt.coc_close[i] = 0.0f;
                    }
                    // A clipped vertex off the focus plane gets a CoC: then it is a defocused triangle.
                    for (int i = 0; i < 3; ++i) gt.coc_open[i] = gt.coc_close[i] = coc(gt.open[i].w);
                    if (!gt.is_static()) ++st.defocused;
                    out.push_back(gt);
                }
                continue;
            }
            if (defocus) ++st.defocused;
            out.push_back(ct);
        }
    }
}

std::vector<ClipTriangle> transform_and_clip_scene(const Scene& scene, FrontEndStats& st) {
    std::vector<ClipTriangle> out;
    out.reserve(scene.triangle_count());
    for (size_t i = 0; i < scene.draws.size(); ++i) transform_and_clip_draw(scene, i, out, st);
    return out;
}

}  // namespace stochz
