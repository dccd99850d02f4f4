#include "depth_function.h"

#include <algorithm>
#include <cmath>

namespace stochz {

const char* depth_function_name(DepthFunctionKind k) {
    static const char* n[kDepthFunctionKinds] = {"static_plane", "translation", "vertex_motion",
                                                 "defocus8", "defocus6", "motion_defocus"};
    return n[int(k)];
}

int depth_function_coefficients(DepthFunctionKind k) {
    static const int n[kDepthFunctionKinds] = {5, 5, 13, 8, 6, 18};
    return n[int(k)];
}

DepthGlobals make_depth_globals(const glm::dmat4& P, double c0, double c1, double xi, int W, int H,
                                DepthFormat fmt) {
    DepthGlobals g;
    // clip z = P[2][2] z_view + P[3][2], w = -z_view  =>  z = a w + b.
    double a = -P[2][2], b = P[3][2];
    g.near_w = a != 0.0 ? -b / a : 0.0;
    if (is_complementary(fmt)) { a = 1.0 - a; b = -b; }
    g.a = float(a);
    g.b = float(b);
    g.c0 = float(c0);
    g.c1 = float(c1);
    g.lens_x = float(0.5 * W);
    g.lens_y = float(-0.5 * H * xi);
    return g;
}

HomogeneousTriangle to_homogeneous(const ClipTriangle& t, int W, int H) {
    HomogeneousTriangle h;
    for (int k = 0; k < 3; ++k) {
        auto conv = [&](const glm::vec4& p) {
            double w = p.w;
            return glm::dvec3((double(p.x) + w) * 0.5 * W, (w - double(p.y)) * 0.5 * H, w);
        };
        h.open[k] = conv(t.open[k]);
        h.close[k] = conv(t.close[k]);
        h.coc_open[k] = t.coc_open[k];
        h.coc_close[k] = t.coc_close[k];
    }
    return h;
}

namespace {
inline double det3(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) { return glm::dot(a, glm::cross(b, c)); }

// Scale numerator and denominator together so the largest denominator
// coefficient is 1: the ratio is unchanged and fp32 stays in range for huge
// or tiny coordinates.
void normalise(double* num, int nn, double* den, int nd) {
    double m = 0;
    for (int i = 0; i < nd; ++i) m = std::max(m, std::abs(den[i]));
    if (!(m > 0) || !std::isfinite(m)) return;
    int e;
    std::frexp(m, &e);
    double s = std::ldexp(1.0, -e);  // a power of two: no rounding
    for (int i = 0; i < nn; ++i) num[i] *= s;
    for (int i = 0; i < nd; ++i) den[i] *= s;
}
}  // namespace

DepthFunction make_depth_function(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g) {
    DepthFunction f;
    f.kind = kind;
    const glm::dvec3* A = h.open;
    glm::dvec3 B[3] = {h.close[0] - A[0], h.close[1] - A[1], h.close[2] - A[2]};
    auto sum_cross = [](const glm::dvec3* P, const glm::dvec3* Q) {
        return glm::cross(P[0], Q[1]) + glm::cross(P[1], Q[2]) + glm::cross(P[2], Q[0]);
    };
    switch (kind) {
        case DepthFunctionKind::StaticPlane:
            break;  // static triangles carry a DepthPlane (depth_plane.h)
        case DepthFunctionKind::Translation: {
            // Motion vectors agree to fp32 rounding (choose_depth_function): use their mean.
            glm::dvec3 m = (B[0] + B[1] + B[2]) / 3.0;
            glm::dvec3 n = sum_cross(A, A);
            double num[3] = {n.x, n.y, n.z};
            double den[2] = {det3(A[0], A[1], A[2]), glm::dot(m, n)};
            normalise(num, 3, den, 2);
            for (int i = 0; i < 3; ++i) f.kd[i] = num[i];
            f.kd[3] = den[0];
            f.kd[4] = den[1];
            break;
        }
        case DepthFunctionKind::VertexMotion: {
            glm::dvec3 n0 = sum_cross(A, A), n1 = sum_cross(A, B) + sum_cross(B, A), n2 = sum_cross(B, B);
            double num[9] = {n0.x, n0.y, n0.z, n1.x, n1.y, n1.z, n2.x, n2.y, n2.z};
            double den[4] = {det3(A[0], A[1], A[2]),
                             det3(B[0], A[1], A[2]) + det3(A[0], B[1], A[2]) + det3(A[0], A[1], B[2]),
                             det3(A[0], B[1], B[2]) + det3(B[0], A[1], B[2]) + det3(B[0], B[1], A[2]),
                             det3(B[0], B[1], B[2])};
            normalise(num, 9, den, 4);
            for (int i = 0; i < 9; ++i) f.kd[i] = num[i];
            for (int i = 0; i < 4; ++i) f.kd[9 + i] = den[i];
            break;
        }
        case DepthFunctionKind::Defocus8:
        case DepthFunctionKind::Defocus6: {
            glm::dvec3 n = sum_cross(A, A);
            const double lx = g.lens_x, ly = g.lens_y, c0 = g.c0, c1 = g.c1;
            double num[5] = {n.x, n.y, n.z, -c1 * lx * n.x, -c1 * ly * n.y};
            double den[3] = {det3(A[0], A[1], A[2]), c0 * lx * n.x, c0 * ly * n.y};
            normalise(num, 5, den, 3);
            if (kind == DepthFunctionKind::Defocus8) {
                for (int i = 0; i < 5; ++i) f.kd[i] = num[i];
                for (int i = 0; i < 3; ++i) f.kd[5 + i] = den[i];
            } else {
                for (int i = 0; i < 3; ++i) f.kd[i] = num[i];
                for (int i = 0; i < 3; ++i) f.kd[3 + i] = den[i];
            }
            break;
        }
        case DepthFunctionKind::MotionDefocus:
            for (int v = 0; v < 3; ++v)
                for (int c = 0; c < 3; ++c) {
                    f.kd[v * 3 + c] = h.open[v][c];
                    f.kd[9 + v * 3 + c] = h.close[v][c];
                }
            break;
    }
    for (int i = 0; i < 18; ++i) f.k[i] = float(f.kd[i]);
    return f;
}

DepthFunction DepthFunction::rebased(double bx, double by) const {
    DepthFunction r = *this;
    double* d = r.kd;
    switch (kind) {
        case DepthFunctionKind::Translation:
            d[2] += d[0] * bx + d[1] * by;
            break;
        case DepthFunctionKind::VertexMotion:
            for (int j = 0; j < 3; ++j) d[3 * j + 2] += d[3 * j] * bx + d[3 * j + 1] * by;
            break;
        case DepthFunctionKind::Defocus8:
        case DepthFunctionKind::Defocus6:
            d[2] += d[0] * bx + d[1] * by;
            break;
        case DepthFunctionKind::MotionDefocus:
            // The shear x' = x - bx w, y' = y - by w (determinant 1) of every vertex.
            // (The pipeline does not re-base this form: its evaluation is
            // already centred on the sample, and re-rounding the vertices costs more.)
            for (int v = 0; v < 6; ++v) {
                d[3 * v] -= bx * d[3 * v + 2];
                d[3 * v + 1] -= by * d[3 * v + 2];
            }
            break;
        default:
            break;
    }
    for (int i = 0; i < 18; ++i) r.k[i] = float(d[i]);
    r.at.x = float(bx);
    r.at.y = float(by);
    return r;
}

float DepthFunction::eval(float x, float y, float t, float u, float v, const DepthGlobals& g) const {
    // Relative to the expansion point (exact for the screen form: all 0).
    x -= at.x;
    y -= at.y;
    t -= at.t;
    u -= at.u;
    v -= at.v;
    float N, D;
    switch (kind) {
        case DepthFunctionKind::Translation:
            N = k[0] * x + k[1] * y + k[2];
            D = k[3] + k[4] * t;
            break;
        case DepthFunctionKind::VertexMotion: {
            float nx = k[0] + t * (k[3] + t * k[6]);
            float ny = k[1] + t * (k[4] + t * k[7]);
            float nz = k[2] + t * (k[5] + t * k[8]);
            N = nx * x + ny * y + nz;
            D = k[9] + t * (k[10] + t * (k[11] + t * k[12]));
            break;
        }
        case DepthFunctionKind::Defocus8:
            N = k[0] * x + k[1] * y + k[2] + k[3] * u + k[4] * v;
            D = k[5] + k[6] * u + k[7] * v;
            break;
        case DepthFunctionKind::Defocus6: {
            float mu = -g.c1 * g.lens_x * k[0], mv = -g.c1 * g.lens_y * k[1];
            N = k[0] * x + k[1] * y + k[2] + mu * u + mv * v;
            D = k[3] + k[4] * u + k[5] * v;
            break;
        }
        case DepthFunctionKind::MotionDefocus: {
            if (motion_vectors) {
                // Local form: vertex 0 and the edges E1 = P1 - P0, E2 = P2 - P0
                // at (t, u, v), moved so the sample sits at the origin. Then
                // N = (E1 x E2)_z and D = P0 . (E1 x E2): the edges are as small
                // as the triangle and keep their relative precision, and
                // q = N / D = 1 / (w0 + P0'_xy . n_xy / n_z) is the plane
                // through vertex 0, whose error scales with the depth spread.
                float P0[3], E[2][3];
                for (int c = 0; c < 3; ++c) P0[c] = k[c] + t * k[9 + c];
                const float cv = g.c0 + g.c1 * P0[2];
                P0[0] += cv * g.lens_x * u;
                P0[1] += cv * g.lens_y * v;
                P0[0] -= x * P0[2];
                P0[1] -= y * P0[2];
                for (int j = 0; j < 2; ++j) {
                    float* e = E[j];
                    for (int c = 0; c < 3; ++c) e[c] = k[3 + 3 * j + c] + t * k[12 + 3 * j + c];
                    const float ce = g.c1 * e[2];  // the lens shear differs by c1 (w_j - w_0)
                    e[0] += ce * g.lens_x * u;
                    e[1] += ce * g.lens_y * v;
                    e[0] -= x * e[2];
                    e[1] -= y * e[2];
                }
                const float nx = E[0][1] * E[1][2] - E[0][2] * E[1][1];
                const float ny = E[0][2] * E[1][0] - E[0][0] * E[1][2];
                const float nz = E[0][0] * E[1][1] - E[0][1] * E[1][0];
                N = nz;
                D = P0[0] * nx + P0[1] * ny + P0[2] * nz;
                break;
            }
            // Vertices at (t, u, v), moved so the sample sits at the origin
            // (x' = x_p - x w, y' = y_p - y w; a shear of determinant 1): then
            // N = sum of (P'_i x P'_j).z and D = det(P'), with far less
            // cancellation than evaluating n . (x, y, 1) with large terms.
            float P[3][3];
            for (int i = 0; i < 3; ++i) {
                for (int c = 0; c < 3; ++c) P[i][c] = k[i * 3 + c] + t * (k[9 + i * 3 + c] - k[i * 3 + c]);
                float c = g.c0 + g.c1 * P[i][2];
                P[i][0] += c * g.lens_x * u;
                P[i][1] += c * g.lens_y * v;
                P[i][0] -= x * P[i][2];
                P[i][1] -= y * P[i][2];
            }
            N = 0;
            for (int i = 0; i < 3; ++i) {
                const float* a = P[i];
                const float* b = P[(i + 1) % 3];
                N += a[0] * b[1] - a[1] * b[0];
            }
            float cx = P[1][1] * P[2][2] - P[1][2] * P[2][1];
            float cy = P[1][2] * P[2][0] - P[1][0] * P[2][2];
            float cz = P[1][0] * P[2][1] - P[1][1] * P[2][0];
            D = P[0][0] * cx + P[0][1] * cy + P[0][2] * cz;
            break;
        }
        default:
            return std::nanf("");
    }
    float q = N / D;
    return g.a + g.b * q;
}

DepthWindows make_depth_windows(const HomogeneousTriangle& h, const DepthGlobals& g) {
    DepthWindows w;
    constexpr int B = DepthWindows::kCount;
    for (int b = 0; b < B; ++b) {
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        bool bounded = true;
        // Every vertex in front of the eye at both ends: the triangle at any t in
        // between is in front too, and a vertex's projection is monotone in t and
        // in each lens coordinate, so the ends' lens-corner projections bound it.
        for (int k = 0; k < 3 && bounded; ++k)
            for (int end = 0; end < 2 && bounded; ++end) {
                const double t = double(b + end) / B;
                const glm::dvec3 P = h.open[k] + t * (h.close[k] - h.open[k]);
                const double c = h.coc_open[k] + t * (h.coc_close[k] - h.coc_open[k]);
                if (!(P.z > 0.0)) { bounded = false; break; }
                for (int su = -1; su <= 1; su += 2)
                    for (int sv = -1; sv <= 1; sv += 2) {
                        const double X = (P.x + c * double(g.lens_x) * su) / P.z;
                        const double Y = (P.y + c * double(g.lens_y) * sv) / P.z;
                        x0 = std::min(x0, X); x1 = std::max(x1, X);
                        y0 = std::min(y0, Y); y1 = std::max(y1, Y);
                    }
            }
        if (!bounded || !(x0 <= x1) || !(y0 <= y1)) { x0 = y0 = -1e30; x1 = y1 = 1e30; }
        w.box[b][0] = float(std::max(x0 - 1.0, -1e30));
        w.box[b][1] = float(std::max(y0 - 1.0, -1e30));
        w.box[b][2] = float(std::min(x1 + 1.0, 1e30));
        w.box[b][3] = float(std::min(y1 + 1.0, 1e30));
    }
    return w;
}

namespace {
bool kind_moves(DepthFunctionKind k) {
    return k == DepthFunctionKind::Translation || k == DepthFunctionKind::VertexMotion ||
           k == DepthFunctionKind::MotionDefocus;
}
bool kind_lens(DepthFunctionKind k) {
    return k == DepthFunctionKind::Defocus8 || k == DepthFunctionKind::Defocus6 || k == DepthFunctionKind::MotionDefocus;
}
}  // namespace

DepthExpansion local_expansion(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g,
                               const DepthWindows& w, int bx, int by) {
    DepthExpansion e;
    e.x = float(bx);
    e.y = float(by);
    if (kind_moves(kind)) {
        // The windows in which the triangle can reach the block (its sample
        // times lie there); their middle minimises |t - t0| over them.
        const float x0 = float(bx), y0 = float(by), x1 = float(bx + kDescriptorBlock), y1 = float(by + kDescriptorBlock);
        int b0 = -1, b1 = -1;
        for (int b = 0; b < DepthWindows::kCount; ++b) {
            const float* q = w.box[b];
            if (q[0] <= x1 && q[2] >= x0 && q[1] <= y1 && q[3] >= y0) {
                if (b0 < 0) b0 = b;
                b1 = b;
            }
        }
        e.t = b0 < 0 ? 0.5f : float(b0 + b1 + 1) * (1.0f / (2 * DepthWindows::kCount));
    }
    if (kind_lens(kind)) {
        // The lens window: the lens coordinates at which the triangle can reach
        // the block (a pixel moves linearly with each lens coordinate, and the
        // triangle's extent is its vertices'), over the time window for moving
        // kinds (monotone in t, so its ends bound it). u0, v0: its middle.
        double t_lo = 0, t_hi = 0;
        if (kind_moves(kind)) {
            t_lo = std::max(0.0, double(e.t) - 1.0 / 32);  // at least the windows around t0
            t_hi = std::min(1.0, double(e.t) + 1.0 / 32);
            const float x0 = float(bx), y0 = float(by), x1 = float(bx + kDescriptorBlock), y1 = float(by + kDescriptorBlock);
            for (int b = 0; b < DepthWindows::kCount; ++b) {
                const float* q = w.box[b];
                if (q[0] <= x1 && q[2] >= x0 && q[1] <= y1 && q[3] >= y0) {
                    t_lo = std::min(t_lo, double(b) / DepthWindows::kCount);
                    t_hi = std::max(t_hi, double(b + 1) / DepthWindows::kCount);
                }
            }
        }
        // Per vertex and window end: pixel X + sx u, Y + sy v.
        double X[6], SX[6], Y[6], SY[6];
        bool ok = true;
        for (int end = 0; end < 2 && ok; ++end)
            for (int k = 0; k < 3; ++k) {
                const double t = end ? t_hi : t_lo;
                const glm::dvec3 P = h.open[k] + t * (h.close[k] - h.open[k]);
                if (!(P.z > 0.0)) { ok = false; break; }
                const double c = double(g.c0) + double(g.c1) * P.z;
                const int i = end * 3 + k;
                X[i] = P.x / P.z;
                Y[i] = P.y / P.z;
                SX[i] = c * double(g.lens_x) / P.z;
                SY[i] = c * double(g.lens_y) / P.z;
            }
        if (ok) {
            auto window_middle = [](const double* P, const double* S, double lo_px, double hi_px) {
                int first = 99, last = -99;
                for (int j = -8; j <= 8; ++j) {
                    const double l = j / 8.0;
                    double mn = 1e300, mx = -1e300;
                    for (int i = 0; i < 6; ++i) {
                        mn = std::min(mn, P[i] + S[i] * l);
                        mx = std::max(mx, P[i] + S[i] * l);
                    }
                    if (mn <= hi_px && mx >= lo_px) {
                        first = std::min(first, j);
                        last = std::max(last, j);
                    }
                }
                // (The 1/8 grid steps move the triangle by at most sx / 8 between samples;
                // a window missed in between only costs accuracy, never correctness.)
                if (first > last) return 0.0f;
                return float(std::round(0.5 * (first + last)) / 8.0) + 0.0f;  // + 0: never -0 (a codec stores +0)
            };
            const double half = 1.0;  // a pixel of margin, as the windows have
            e.u = window_middle(X, SX, bx - half, bx + kDescriptorBlock + half);
            e.v = window_middle(Y, SY, by - half, by + kDescriptorBlock + half);
        }
    }
    return e;
}

DepthFunction make_local_depth_function(DepthFunctionKind kind, const HomogeneousTriangle& h, const DepthGlobals& g,
                                        const DepthExpansion& point_in) {
    // Only the dimensions the kind depends on (a triangle without CoC has no
    // lens shear even in a frame with a lens).
    DepthExpansion e = point_in;
    if (!kind_moves(kind)) e.t = 0.0f;
    if (!kind_lens(kind)) e.u = e.v = 0.0f;
    const double bx = e.x, by = e.y, t0 = e.t, u0 = e.u, v0 = e.v;
    const double lx = g.lens_x, ly = g.lens_y, c0 = g.c0, c1 = g.c1;
    // Shear to the block corner (x' = x - bx w) and by the lens at (u0, v0)
    // (x' = x + c(w) lx u0 with c = c0 + c1 w); a motion vector takes only the
    // parts linear in the vertex (no c0). Both have determinant 1 and keep the
    // descriptor's form (the lens shear of what remains is c(w) lx (u - u0)).
    auto point = [&](glm::dvec3 P) {
        const double c = c0 + c1 * P.z;
        P.x += c * lx * u0 - bx * P.z;
        P.y += c * ly * v0 - by * P.z;
        return P;
    };
    auto vec = [&](glm::dvec3 M) {
        M.x += c1 * M.z * lx * u0 - bx * M.z;
        M.y += c1 * M.z * ly * v0 - by * M.z;
        return M;
    };
    HomogeneousTriangle m = h;
    glm::dvec3 A[3], Bm[3];
    for (int k = 0; k < 3; ++k) {
        const glm::dvec3 motion = h.close[k] - h.open[k];
        A[k] = point(h.open[k] + t0 * motion);
        Bm[k] = vec(motion);
        m.open[k] = A[k];
        m.close[k] = A[k] + Bm[k];
        const double cm = h.coc_close[k] - h.coc_open[k];
        m.coc_open[k] = h.coc_open[k] + t0 * cm;
        m.coc_close[k] = m.coc_open[k] + cm;
    }
    DepthFunction f;
    if (kind == DepthFunctionKind::MotionDefocus) {
        // A base vertex and the edges from it at e, then their motion
        // vectors, each computed in double and rounded once (the edges keep
        // the triangle's shape to fp32 precision however far it is from e).
        // The base is the vertex nearest the block's centre (homogeneous
        // distance at t0), the vertices rotated cyclically so N and D keep
        // their signs: the plane through it is evaluated over the shortest offsets.
        const double half = 0.5 * kDescriptorBlock;
        int b0 = 0;
        double best = 1e300;
        for (int k = 0; k < 3; ++k) {
            const double d = std::abs(A[k].x - half * A[k].z) + std::abs(A[k].y - half * A[k].z);
            if (d < best) { best = d; b0 = k; }  // NaN never wins: vertex 0 stays
        }
        const int b1 = (b0 + 1) % 3, b2 = (b0 + 2) % 3;
        f.kind = kind;
        f.motion_vectors = true;
        for (int c = 0; c < 3; ++c) {
            f.kd[c] = A[b0][c];
            f.kd[3 + c] = A[b1][c] - A[b0][c];
            f.kd[6 + c] = A[b2][c] - A[b0][c];
            f.kd[9 + c] = Bm[b0][c];
            f.kd[12 + c] = Bm[b1][c] - Bm[b0][c];
            f.kd[15 + c] = Bm[b2][c] - Bm[b0][c];
        }
        for (int i = 0; i < 18; ++i) f.k[i] = float(f.kd[i]);
    } else {
        f = make_depth_function(kind, m, g);
    }
    f.at = e;
    return f;
}

DepthFunctionKind choose_depth_function(const ClipTriangle& t, bool defocus6) {
    bool moving = false, lens = false;
    for (int i = 0; i < 3; ++i) {
        moving = moving || t.open[i] != t.close[i];
        lens = lens || t.coc_open[i] != 0.0f || t.coc_close[i] != 0.0f;
    }
    if (moving && lens) return DepthFunctionKind::MotionDefocus;
    if (lens) return defocus6 ? DepthFunctionKind::Defocus6 : DepthFunctionKind::Defocus8;
    // Equal motion vectors (x, y, w; z follows from w) up to the rounding of the
    // fp32 record (8 ulps of the coordinates): translation.
    bool equal = true;
    for (int i = 1; i < 3 && equal; ++i)
        for (int c : {0, 1, 3}) {
            double di = double(t.close[i][c]) - double(t.open[i][c]);
            double d0 = double(t.close[0][c]) - double(t.open[0][c]);
            double mag = std::max({std::abs(double(t.open[i][c])), std::abs(double(t.close[i][c])),
                                   std::abs(double(t.open[0][c])), std::abs(double(t.close[0][c])), 1e-30});
            equal = equal && std::abs(di - d0) <= 8.0 * mag * 0x1p-24;
        }
    return equal ? DepthFunctionKind::Translation : DepthFunctionKind::VertexMotion;
}

long double reference_depth(const ClipTriangle& t, const DepthGlobals& g, int W, int H, long double x, long double y,
                            long double tt, long double u, long double v, bool complementary) {
    const long double xi = -(long double)g.lens_y / (0.5L * H);
    long double P[3][3], z[3];
    for (int k = 0; k < 3; ++k) {
        long double c[4];
        for (int i = 0; i < 4; ++i) c[i] = (long double)t.open[k][i] + tt * ((long double)t.close[k][i] - t.open[k][i]);
        long double coc = (long double)t.coc_open[k] + tt * ((long double)t.coc_close[k] - t.coc_open[k]);
        long double cx = c[0] + coc * u, cy = c[1] + coc * xi * v, w = c[3];
        P[k][0] = (cx + w) * 0.5L * W;
        P[k][1] = (w - cy) * 0.5L * H;
        P[k][2] = w;
        z[k] = c[2];
    }
    long double num = 0, den = 0;
    for (int k = 0; k < 3; ++k) {
        const long double* a = P[(k + 1) % 3];
        const long double* b = P[(k + 2) % 3];
        long double ex = a[1] * b[2] - a[2] * b[1], ey = a[2] * b[0] - a[0] * b[2], ez = a[0] * b[1] - a[1] * b[0];
        long double e = ex * x + ey * y + ez;
        num += e * z[k];
        den += e * P[k][2];
    }
    long double d = num / den;
    return complementary ? 1.0L - d : d;
}

}  // namespace stochz
