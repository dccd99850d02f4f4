// What the geometry front end hands the rasterizer: one record per triangle
// after clipping, in clip space at shutter open and close, with each vertex's
// clip-space circle-of-confusion radius (CONTRACT.md, triangles.bin).
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

namespace stochz {

struct ClipTriangle {
    glm::vec4 open[3];    // clip-space (x, y, z, w) at t = 0
    glm::vec4 close[3];   // at t = 1
    float coc_open[3] = {0, 0, 0};
    float coc_close[3] = {0, 0, 0};
    uint32_t draw = 0;
    uint32_t flags = 0;   // RenderState::flags()

    bool is_static() const {
        for (int i = 0; i < 3; ++i)
            if (open[i] != close[i] || coc_open[i] != 0.0f || coc_close[i] != 0.0f) return false;
        return true;
    }
};

// triangles.bin record: 30 floats then draw and flags as uint32 (32 words).
constexpr int kTriangleRecordWords = 32;
void pack_triangle_record(const ClipTriangle& t, uint32_t out[kTriangleRecordWords]);
ClipTriangle unpack_triangle_record(const uint32_t in[kTriangleRecordWords]);

}  // namespace stochz
