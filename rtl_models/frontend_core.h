// Geometry front end core: object space -> clip space (proj * view * model),
// view-frustum clipping (near, far, guard band), rounding to the fp32 records
// the rasterizer receives.
#pragma once
#include <vector>

#include "clipper.h"
#include "scene.h"
#include "triangle.h"

namespace stochz {

struct FrontEndStats {
    ClipStats clip;
    uint64_t non_finite = 0;  // triangles dropped because a transform produced NaN/Inf
};

// Appends the clipped triangles of draw `draw_index` to out (API order).
void transform_and_clip_draw(const Scene& scene, size_t draw_index, std::vector<ClipTriangle>& out,
                             FrontEndStats& stats);

// All draws, in order.
std::vector<ClipTriangle> transform_and_clip_scene(const Scene& scene, FrontEndStats& stats);

}  // namespace stochz
