// Bounds of a moving or defocused triangle per time bin, for the stochastic
// traversal (raster.traversal=hull).
//
// The shutter is cut into K equal time bins (K a power of two, chosen per
// triangle from how far its vertices move on screen, so a bin moves them by
// about a pixel). For each bin:
//  - a screen box holding the triangle at every (t, u, v) of the bin (a tile
//    the box misses has no candidate sample in that bin);
//  - when every vertex is in front of the near plane over the bin, a convex
//    polygon (up to kMaxPlanes half-planes) in lens-compensated coordinates:
//    a sample at (x, y, t, u, v) of the bin can be covered only if
//        n . ((x, y) - (ax u, ay v)) <= h + |n_x| dx |u| + |n_y| dy |v|
//    for every plane (n, h).
// Why it holds (Laine et al. 2011 bound the same quantities in dual space; this
// is the primal form): in pixels a vertex sits at s_k(t) + (alpha_k(t) u,
// beta_k(t) v), with s_k(t) the projected lens-centre position, a projective
// image of a segment (so on the segment between its bin-end positions while
// w > 0), and alpha_k = c_k(t) W/2 / w_k(t), monotone in t. A covered point p
// is a convex combination of the three vertices, so p - (ax u, ay v) lies in the
// hull of the six bin-end positions s_ke, grown by |alpha_k - ax| |u| <= dx |u|
// (and the same in y). Each plane is a support line of those six points in a
// chosen direction (the triangle's edge normals, the axes, across the motion),
// so the polygon contains the hull whatever the directions are: the choice
// only decides how tight it is.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "depth_function.h"

namespace stochz {

struct TimeBin {
    static constexpr int kMaxPlanes = 9;
    float box[4];    // x0, y0, x1, y1 in pixels (all lens positions), widened outwards
    bool hull;       // the planes are valid (every vertex at w >= near over the bin)
    int planes;
    float ax, ay;    // lens compensation, pixels per unit of u (x) and of v (y)
    double dx, dy;   // spread of the vertices' shear around (ax, ay)
    double nx[kMaxPlanes], ny[kMaxPlanes], h[kMaxPlanes];
    // The planes as the fp32 test uses them: n, and the growth per unit |u|, |v| (|n_x| dx, |n_y| dy).
    float fnx[kMaxPlanes], fny[kMaxPlanes], fkx[kMaxPlanes], fky[kMaxPlanes];
};

struct StochasticBounds {
    static constexpr int kGroup = 8;  // bins a group; a group's box is the union of its bins' boxes
    int bins = 0;       // K
    int log2_bins = 0;
    std::vector<TimeBin> bin;
    std::vector<std::array<float, 4>> group_box;  // ceil(K / kGroup) boxes: a tile skips 8 bins at a time
};

// Screen box of the triangle over times [t0, t1] and every lens position;
// false when a vertex may be at or behind w = 0 there (no bound). This is the
// bound the brute traversal's time buckets use (near-plane crossings bounded
// where an edge meets w = near).
bool interval_screen_box(const HomogeneousTriangle& h, const DepthGlobals& g, double t0, double t1, double box[4]);

// Pixels of screen motion (largest vertex displacement, lens shear change
// included) over the shutter; a negative value when a vertex is not in front
// of the near plane at both shutter ends.
double screen_motion_px(const HomogeneousTriangle& h, const DepthGlobals& g);

// Bins of the triangle; max_bins a power of two.
void make_time_bins(const HomogeneousTriangle& h, const DepthGlobals& g, int max_bins, double px_per_bin,
                    StochasticBounds& out);

}  // namespace stochz
