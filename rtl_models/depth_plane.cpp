#include "depth_plane.h"

namespace stochz {

DepthPlane make_depth_plane(const double sx[3], const double sy[3], const double v[3],
                            double xr, double yr) {
    double x1 = sx[1] - sx[0], y1 = sy[1] - sy[0];
    double x2 = sx[2] - sx[0], y2 = sy[2] - sy[0];
    double d1 = v[1] - v[0], d2 = v[2] - v[0];
    double area = x1 * y2 - x2 * y1;
    DepthPlane p;
    double A = 0, B = 0;
    if (area != 0.0) {
        A = (d1 * y2 - d2 * y1) / area;
        B = (d2 * x1 - d1 * x2) / area;
    }
    p.A = float(A);
    p.B = float(B);
    p.C = float(v[0] + A * (xr - sx[0]) + B * (yr - sy[0]));
    p.xr = float(xr);
    p.yr = float(yr);
    return p;
}

}  // namespace stochz
