// Depth-function descriptors of Paper III (§3-5, Appendix A): what the
// rasterizer sends downstream with each tile of a moving or defocused
// triangle, and what a GPE codec stores. Every descriptor is a handful of
// fp32 coefficients plus per-frame globals, and sample depth is computed from
// exactly these fp32 values.
//
// All of them are instances of one identity. Write a vertex in
// pixel-homogeneous coordinates P = ((x + w) W/2, (w - y) H/2, w) (clip x, y, w
// through the viewport, without the division). For a sample s = (px, py, 1)
// the edge functions are e_k = (P_i x P_j) . s and, since clip z = a w + b for a
// perspective projection,
//
//     d(s) = a + b * N / D,   N = (sum_k P_i x P_j) . s,   D = det(P0, P1, P2)
//
// (the perspective-correct barycentrics are e_k / D; D is the backface status).
// Motion makes P linear in t, the thin lens adds c(w) (u W/2, -xi v H/2, 0)
// with c = c0 + c1 w:
//   Translation    equal motion vectors: N constant, D linear in t     5 coefficients (Eq. 22)
//   VertexMotion   per-vertex motion: N quadratic in t (3 x 3),         13 (Eq. 19)
//                  D cubic in t
//   Defocus8       N = h.s + m_u u + m_v v,  D = D0 + Du u + Dv v       8 (Eq. 32)
//   Defocus6       m_u = -c1 (W/2) h_x, m_v = +c1 xi (H/2) h_y          6 (the addendum, corrected
//                  from the globals                                        as in BRIEF.md)
//   MotionDefocus  the 18 raw vertex values (x, y, w of 3 vertices at     18
//                  open and close, pixel-homogeneous)
// For complementary formats v = 1 - d = (1 - a) - b N / D: only the globals change.
//
// Where the coefficients are expanded (raster.descriptor_origin, DescriptorOrigin):
// Paper III writes them around the screen origin and t = u = v = 0; evaluated
// in fp32 that cancels terms of the size of the screen position, the motion
// and the lens shift against a small result (docs/NUMERICS.md). The local form
// expands each descriptor around a point near the samples it serves: the
// corner of the sample's 8x8-pixel block, the middle of the time window in
// which the triangle can reach that block, and the lens position that brings
// it there. Same kinds, same coefficient counts, same evaluation; only the
// point (DepthExpansion) and the coefficients' values differ.
// Layouts: docs/BIT_LAYOUTS.md.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

#include "depth_format.h"
#include "triangle.h"

namespace stochz {

enum class DepthFunctionKind : uint8_t {
    StaticPlane = 0, Translation = 1, VertexMotion = 2, Defocus8 = 3, Defocus6 = 4, MotionDefocus = 5
};
constexpr int kDepthFunctionKinds = 6;
const char* depth_function_name(DepthFunctionKind k);
int depth_function_coefficients(DepthFunctionKind k);  // 5 (plane with its reference point), 5, 13, 8, 6, 18

// Where descriptors are expanded (raster.descriptor_origin).
//   Screen: around the screen origin and t = u = v = 0 (Paper III as printed).
//   Grid8:  re-based on each 8x8 block's corner in x, y only, from the screen
//           form's unrounded coefficients (kept to reproduce earlier results).
//   Local:  around a point per 8x8 block in (x, y, t, u, v), computed in double
//           from the vertices moved there (local_expansion, make_local_depth_function).
enum class DescriptorOrigin : uint8_t { Screen = 0, Grid8 = 1, Local = 2 };
constexpr int kDescriptorBlock = 8;  // pixels: the fixed grid of Grid8 and Local

// Per-frame constants every descriptor shares.
struct DepthGlobals {
    float a = 0, b = 0;            // v = a + b N / D (already flipped for complementary formats)
    float c0 = 0, c1 = 0;          // clip-space circle of confusion c = c0 + c1 w (signed)
    float lens_x = 0, lens_y = 0;  // pixel-homogeneous shear a unit lens coordinate gives: W/2, -xi H/2
    double near_w = 0;             // clip w where clip z = 0 (the near plane); visible points have w >= near_w
    // Descriptor origin. The grid is fixed, so the depth buffer does not depend
    // on the tile configuration; the choice changes the fp32 arithmetic, and so
    // the depth buffer's bits, by the evaluation error (docs/NUMERICS.md).
    DescriptorOrigin origin = DescriptorOrigin::Screen;
};

// From the projection (clip z = a w + b), the lens and the viewport.
DepthGlobals make_depth_globals(const glm::dmat4& proj, double coc_c0, double coc_c1, double lens_aspect_xi,
                                int width, int height, DepthFormat fmt);

// The point a descriptor is expanded around: its polynomials are in
// (x - x0, y - y0, t - t0, u - u0, v - v0). All fields are exact fp32 values
// on coarse grids (x0, y0 block corners; t0 a multiple of 1/32; u0, v0 of 1/8),
// so the differences are exact or nearly so and a codec can store the point in
// a few bits (docs/CODECS_FUNCTION.md).
struct DepthExpansion {
    float x = 0, y = 0, t = 0, u = 0, v = 0;
    bool operator==(const DepthExpansion& o) const {
        return x == o.x && y == o.y && t == o.t && u == o.u && v == o.v;
    }
    bool operator!=(const DepthExpansion& o) const { return !(*this == o); }
};

struct DepthFunction {
    DepthFunctionKind kind = DepthFunctionKind::StaticPlane;
    float k[18] = {};
    double kd[18] = {};  // the same coefficients before rounding (for re-basing)
    DepthExpansion at;   // expansion point (all 0: Paper III's screen form)
    // MotionDefocus only, the local form: k[0..8] are vertex 0 and the edges
    // P1 - P0, P2 - P0 at `at`, k[9..17] their motion vectors (each computed in
    // double and rounded once); false: k[0..8] the vertices at shutter open and
    // k[9..17] at close (Paper III's 18 values).
    bool motion_vectors = false;

    // v at pixel position (x, y), time t, lens (u, v), all absolute: the
    // expansion point is subtracted first. May be non-finite when D = 0.
    float eval(float x, float y, float t, float u, float v, const DepthGlobals& g) const;

    // The descriptor with its origin moved to pixel (bx, by), computed from
    // the unrounded coefficients and rounded once (DescriptorOrigin::Grid8).
    DepthFunction rebased(double bx, double by) const;
};

// Pixel-homogeneous vertices of a clip-space triangle record, in double.
struct HomogeneousTriangle {
    glm::dvec3 open[3], close[3];  // (xp, yp, w) without the lens
    double coc_open[3], coc_close[3];
};
HomogeneousTriangle to_homogeneous(const ClipTriangle& t, int width, int height);

// Sets up the descriptor of `kind` for the triangle (coefficients computed in
// double from the record, rounded once to fp32).
DepthFunction make_depth_function(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g);

// Screen bounds of a moving or defocused triangle per time window (1/16 of the
// shutter each, over every lens position), for choosing expansion points; a
// window whose ends put a vertex at w <= 0 is unbounded. Computed from the
// vertices only, so it does not depend on how coverage is traversed.
struct DepthWindows {
    static constexpr int kCount = 16;
    float box[kCount][4];  // x0, y0, x1, y1; widened by a pixel
};
DepthWindows make_depth_windows(const HomogeneousTriangle& h, const DepthGlobals& g);

// The local expansion point of a kind for the block with corner (bx, by)
// (multiples of kDescriptorBlock): the corner; for moving kinds t0 = the middle
// of the time windows whose bounds meet the block (1/2 if none), a multiple of
// 1/32; for lens kinds (u0, v0) = the middle of the lens coordinates, on the 1/8
// grid of [-1, 1], at which the triangle's extent (over those time windows)
// meets the block (0 if none): the samples a block holds lie near the point.
DepthExpansion local_expansion(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g,
                               const DepthWindows& w, int bx, int by);

// The descriptor of `kind` expanded around `e`: the vertices are moved to e
// in double (sheared to the block corner, taken at t0, lens-sheared by
// (u0, v0); each a map of determinant 1 that keeps the descriptor's form),
// then set up as make_depth_function does (MotionDefocus: vertices at e and
// motion vectors). Evaluate with eval() at absolute coordinates.
DepthFunction make_local_depth_function(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g,
                                        const DepthExpansion& e);

// The cheapest exact kind for a non-static triangle (StaticPlane is never returned;
// static triangles take the integer path). defocus6: use the 6-coefficient form.
DepthFunctionKind choose_depth_function(const ClipTriangle& t, bool defocus6);

// Reference: v from the record in long double, straight from the vertices at
// (t, u, v) (interpolating z/w through the edge functions), for error studies.
long double reference_depth(const ClipTriangle& t, const DepthGlobals& g, int width, int height,
                            long double x, long double y, long double tt, long double u, long double v,
                            bool complementary);

}  // namespace stochz
