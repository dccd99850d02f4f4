#include "triangle.h"

#include <cstring>

namespace stochz {

void pack_triangle_record(const ClipTriangle& t, uint32_t out[kTriangleRecordWords]) {
    float f[30];
    for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 4; ++c) {
            f[v * 4 + c] = t.open[v][c];
            f[12 + v * 4 + c] = t.close[v][c];
        }
    for (int v = 0; v < 3; ++v) {
        f[24 + v] = t.coc_open[v];
        f[27 + v] = t.coc_close[v];
    }
    std::memcpy(out, f, sizeof f);
    out[30] = t.draw;
    out[31] = t.flags;
}

ClipTriangle unpack_triangle_record(const uint32_t in[kTriangleRecordWords]) {
    float f[30];
    std::memcpy(f, in, sizeof f);
    ClipTriangle t;
    for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 4; ++c) {
            t.open[v][c] = f[v * 4 + c];
            t.close[v][c] = f[12 + v * 4 + c];
        }
    for (int v = 0; v < 3; ++v) {
        t.coc_open[v] = f[24 + v];
        t.coc_close[v] = f[27 + v];
    }
    t.draw = in[30];
    t.flags = in[31];
    return t;
}

}  // namespace stochz
