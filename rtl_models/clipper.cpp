#include "clipper.h"

namespace stochz {

namespace {
// Signed distance to plane k (inside when >= 0).
inline double plane_dist(int k, const glm::dvec4& p) {
    switch (k) {
        case 0: return p.z;                       // near
        case 1: return p.w - p.z;                 // far
        case 2: return kGuardBand * p.w - p.x;    // right guard band
        case 3: return kGuardBand * p.w + p.x;    // left
        case 4: return kGuardBand * p.w - p.y;    // top
        default: return kGuardBand * p.w + p.y;   // bottom
    }
}
}  // namespace

void clip_triangle(const glm::dvec4 v[3], std::vector<glm::dvec4>& out, ClipStats& st, unsigned planes) {
    ++st.in;
    unsigned out_all = 0x3f, out_any = 0;
    for (int i = 0; i < 3; ++i) {
        unsigned code = 0;
        for (int k = 0; k < 6; ++k)
            if ((planes >> k & 1u) && !(plane_dist(k, v[i]) >= 0.0)) code |= 1u << k;  // NaN counts as outside
        out_all &= code;
        out_any |= code;
    }
    if (out_all) { ++st.trivially_rejected; return; }
    if (!out_any) {
        ++st.trivially_accepted;
        ++st.out;
        out.insert(out.end(), v, v + 3);
        return;
    }
    ++st.clipped;
    // Sutherland-Hodgman against the planes the triangle crosses.
    glm::dvec4 buf_a[12], buf_b[12];
    glm::dvec4* poly = buf_a;
    glm::dvec4* next = buf_b;
    int n = 3;
    for (int i = 0; i < 3; ++i) poly[i] = v[i];
    for (int k = 0; k < 6 && n >= 3; ++k) {
        if (!(out_any & (1u << k))) continue;
        int m = 0;
        for (int i = 0; i < n; ++i) {
            const glm::dvec4& a = poly[i];
            const glm::dvec4& b = poly[(i + 1) % n];
            double da = plane_dist(k, a), db = plane_dist(k, b);
            bool ina = da >= 0.0, inb = db >= 0.0;
            if (ina) next[m++] = a;
            if (ina != inb) {
                double s = da / (da - db);
                glm::dvec4 p = a + (b - a) * s;
                // Put the new vertex exactly on the plane it was clipped to.
                if (k == 0) p.z = 0.0;
                else if (k == 1) p.z = p.w;
                next[m++] = p;
            }
        }
        std::swap(poly, next);
        n = m;
    }
    if (n < 3) return;
    for (int i = 1; i + 1 < n; ++i) {
        out.push_back(poly[0]);
        out.push_back(poly[i]);
        out.push_back(poly[i + 1]);
        ++st.out;
    }
}

}  // namespace stochz
