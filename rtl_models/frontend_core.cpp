#include "frontend_core.h"

#include <cmath>

namespace stochz {

void transform_and_clip_draw(const Scene& scene, size_t draw_index, std::vector<ClipTriangle>& out,
                             FrontEndStats& st) {
    const Draw& d = scene.draws[draw_index];
    const glm::dmat4 mvp = scene.camera.proj * scene.camera.view * d.model;
    const Mesh& m = *d.mesh;
    std::vector<glm::dvec4> clip(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) clip[i] = mvp * glm::dvec4(m.positions[i], 1.0);
    const uint32_t flags = d.state.flags();
    std::vector<glm::dvec4> poly;
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        glm::dvec4 v[3] = {clip[m.indices[t]], clip[m.indices[t + 1]], clip[m.indices[t + 2]]};
        bool finite = true;
        for (auto& p : v)
            for (int c = 0; c < 4; ++c) finite = finite && std::isfinite(p[c]);
        if (!finite) { ++st.non_finite; continue; }
        poly.clear();
        clip_triangle(v, poly, st.clip);
        for (size_t k = 0; k + 2 < poly.size(); k += 3) {
            ClipTriangle ct;
            for (int i = 0; i < 3; ++i) {
                ct.open[i] = glm::vec4(poly[k + i]);
                // Rounding may push a clipped vertex a hair outside 0 <= z <= w; per-sample
                // depth is clamped to [0, 1] in any case.
                ct.close[i] = ct.open[i];
            }
            ct.draw = uint32_t(draw_index);
            ct.flags = flags;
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
