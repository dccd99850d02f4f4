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

// Per-frame constants every descriptor shares.
struct DepthGlobals {
    float a = 0, b = 0;            // v = a + b N / D (already flipped for complementary formats)
    float c0 = 0, c1 = 0;          // clip-space circle of confusion c = c0 + c1 w (signed)
    float lens_x = 0, lens_y = 0;  // pixel-homogeneous shear a unit lens coordinate gives: W/2, -xi H/2
    double near_w = 0;             // clip w where clip z = 0 (the near plane); visible points have w >= near_w
    // Descriptor origin: false = screen-absolute pixel positions (Paper III as
    // printed); true = each 8x8-pixel block of the screen has the descriptor
    // re-based on its own corner (a fixed grid, independent of the tile
    // configuration), which removes most of the cancellation (NUMERICS.md).
    bool grid8 = false;
};

// From the projection (clip z = a w + b), the lens and the viewport.
DepthGlobals make_depth_globals(const glm::dmat4& proj, double coc_c0, double coc_c1, double lens_aspect_xi,
                                int width, int height, DepthFormat fmt);

struct DepthFunction {
    DepthFunctionKind kind = DepthFunctionKind::StaticPlane;
    float k[18] = {};
    double kd[18] = {};  // the same coefficients before rounding (for re-basing)

    // v at pixel position (x, y), time t, lens (u, v); may be non-finite when D = 0.
    // (x, y) are relative to the descriptor's origin (0, 0 unless re-based).
    float eval(float x, float y, float t, float u, float v, const DepthGlobals& g) const;

    // The descriptor with its origin moved to pixel (bx, by), computed from
    // the unrounded coefficients and rounded once: evaluate it at (x - bx, y - by).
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

// The cheapest exact kind for a non-static triangle (StaticPlane is never returned;
// static triangles take the integer path). defocus6: use the 6-coefficient form.
DepthFunctionKind choose_depth_function(const ClipTriangle& t, bool defocus6);

// Reference: v from the record in long double, straight from the vertices at
// (t, u, v) (interpolating z/w through the edge functions), for error studies.
long double reference_depth(const ClipTriangle& t, const DepthGlobals& g, int width, int height,
                            long double x, long double y, long double tt, long double u, long double v,
                            bool complementary);

}  // namespace stochz
