// Depth-function descriptor of a static triangle (Paper III: the "static
// plane", 3 coefficients) as the rasterizer sends it downstream and a plane
// codec would store it: fp32 coefficients around an fp32 reference point.
//
//   v(x, y) = C + A * (x - xr) + B * (y - yr)         all in fp32, this order
//
// v is d = z/w, or 1 - d for complementary formats (set up on 1 - d so no
// precision is lost near the far plane). Sample positions and the reference
// point lie on the 1/256 subpixel grid inside the screen, so x - xr is exact;
// the only roundings are the two products and two sums. Each fp32 operation is
// monotone in its inputs, so v is monotone in x and in y: over a rectangle of
// sample positions its extremes lie at the corners, which is how the
// rasterizer gets exact, conservative tile bounds.
#pragma once
#include <cstdint>

namespace stochz {

struct DepthPlane {
    float A = 0, B = 0, C = 0;
    float xr = 0, yr = 0;

    float eval(float x, float y) const {
        float dx = x - xr;
        float dy = y - yr;
        float ax = A * dx;
        float by = B * dy;
        float s = C + ax;
        return s + by;
    }
};

// Plane through three screen points (pixels, double) with values v0..v2, with
// its reference point at (xr, yr) (on the subpixel grid, inside the screen).
DepthPlane make_depth_plane(const double sx[3], const double sy[3], const double v[3],
                            double xr, double yr);

}  // namespace stochz
