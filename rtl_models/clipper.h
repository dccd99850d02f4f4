// Clip-space polygon clipping of the geometry front end.
//
// Planes: near z >= 0, far z <= w, and a guard band |x|, |y| <= kGuardBand * w
// that keeps snapped screen coordinates inside the rasterizer's integer range
// (so edge functions never overflow int64). Inside the guard band the
// rasterizer's scissor does the rest. Triangles wholly inside pass untouched.
#pragma once
#include <vector>

#include <glm/glm.hpp>

namespace stochz {

constexpr double kGuardBand = 32.0;

struct ClipStats {
    uint64_t in = 0, trivially_accepted = 0, trivially_rejected = 0, clipped = 0, out = 0;
};

constexpr unsigned kClipAllPlanes = 0x3f;   // near, far, guard band
constexpr unsigned kClipDepthPlanes = 0x3;  // near and far only (defocused triangles: the lens shear moves x, y)

// Clips one triangle (double clip-space vertices) against `planes`; appends
// the resulting triangles (a fan of the clipped polygon, same winding) to out.
void clip_triangle(const glm::dvec4 v[3], std::vector<glm::dvec4>& out_vertices, ClipStats& stats,
                   unsigned planes = kClipAllPlanes);

}  // namespace stochz
