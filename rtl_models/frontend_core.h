// Geometry front end core: object space -> clip space (proj * view * model),
// view-frustum clipping (near, far, guard band), rounding to the fp32 records
// the rasterizer receives.
#pragma once
#include <vector>

#include "clipper.h"
#include "depth_function.h"
#include "scene.h"
#include "triangle.h"

namespace stochz {

struct FrontEndStats {
    ClipStats clip;
    uint64_t non_finite = 0;      // triangles dropped because a transform produced NaN/Inf
    uint64_t moving = 0;          // sent unclipped with motion (per-sample depth clip)
    uint64_t moving_rejected = 0; // wholly in front of the near or behind the far plane all shutter long
    uint64_t defocused = 0;       // with a non-zero circle of confusion
};

// Thin lens in clip space (thesis Eq. 10-12): a vertex at clip w is sheared by
// c u in x and c xi v in y with c = c0 + c1 w, for lens position (u, v) on the
// unit disk. From the thin-lens ray through the lens point (R u, R a v, 0)
// and the focus-plane point of the pixel: c0 = -P00 R, c1 = P00 R / F (signed:
// negative in front of the focus plane), xi = a P11 / P00 (lens aspect a).
struct LensCoefficients {
    double c0 = 0, c1 = 0, xi = 1;
};
LensCoefficients lens_coefficients(const Camera& cam);

// The per-frame constants of the depth-function descriptors.
DepthGlobals scene_depth_globals(const Scene& scene, DepthFormat fmt);

// Appends the clipped triangles of draw `draw_index` to out (API order).
void transform_and_clip_draw(const Scene& scene, size_t draw_index, std::vector<ClipTriangle>& out,
                             FrontEndStats& stats);

// All draws, in order.
std::vector<ClipTriangle> transform_and_clip_scene(const Scene& scene, FrontEndStats& stats);

}  // namespace stochz
