#include "procedural.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

#include "animation.h"

namespace stochz {
namespace procedural {

namespace {

const double kPi = 3.14159265358979323846;

bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

void check_grid(int nx, int nz, const char* what) {
    if (nx < 1 || nz < 1 || nx > kMaxGridSubdiv || nz > kMaxGridSubdiv ||
        uint64_t(nx) * uint64_t(nz) > kMaxGridQuads)
        throw std::invalid_argument(std::string(what) + ": grid subdivisions out of range");
}

// (nx+1)*(nz+1) vertices in XZ, centred; heights from h(x, z).
template <class HeightFn>
std::shared_ptr<Mesh> grid_mesh(const std::string& name, double sx, double sz, int nx, int nz,
                                HeightFn h) {
    auto m = std::make_shared<Mesh>();
    m->name = name;
    const size_t vx = size_t(nx) + 1, vz = size_t(nz) + 1;
    m->positions.reserve(vx * vz);
    for (size_t k = 0; k < vz; ++k) {
        const double z = -0.5 * sz + sz * double(k) / double(nz);
        for (size_t i = 0; i < vx; ++i) {
            const double x = -0.5 * sx + sx * double(i) / double(nx);
            m->positions.emplace_back(x, h(x, z), z);
        }
    }
    m->indices.reserve(size_t(nx) * size_t(nz) * 6);
    for (size_t k = 0; k < size_t(nz); ++k) {
        for (size_t i = 0; i < size_t(nx); ++i) {
            const uint32_t v00 = uint32_t(k * vx + i), v10 = v00 + 1;
            const uint32_t v01 = uint32_t(v00 + vx), v11 = v01 + 1;
            // Counter-clockwise seen from +y.
            m->indices.insert(m->indices.end(), {v00, v01, v10, v10, v01, v11});
        }
    }
    return m;
}

struct Wave {
    double kx, kz, phase, weight;
};

std::vector<Wave> terrain_waves(const TerrainParams& p) {
    Rng rng(0x7e77a1ull ^ (uint64_t(p.seed) << 17) ^ uint64_t(p.seed));
    std::vector<Wave> w;
    const double extent = std::min(p.size_x, p.size_z);
    double wavelength = extent / rng.uniform(1.2, 2.0);
    double weight = 1.0, total = 0.0;
    for (int o = 0; o < p.octaves; ++o) {
        const double ang = rng.uniform(0.0, 2.0 * kPi);
        const double k = 2.0 * kPi / wavelength;
        w.push_back({k * std::cos(ang), k * std::sin(ang), rng.uniform(0.0, 2.0 * kPi), weight});
        total += weight;
        wavelength /= rng.uniform(1.8, 2.3);
        weight *= 0.5;
    }
    for (auto& x : w) x.weight /= total;  // sum of |weights| = 1: |h| <= amplitude
    return w;
}

double eval_waves(const std::vector<Wave>& w, double amp, double x, double z) {
    double h = 0.0;
    for (const auto& s : w) h += s.weight * std::sin(s.kx * x + s.kz * z + s.phase);
    return amp * h;
}

void check_terrain(const TerrainParams& p) {
    if (!finite_pos(p.size_x) || !finite_pos(p.size_z))
        throw std::invalid_argument("terrain: size must be > 0");
    check_grid(p.nx, p.nz, "terrain");
    if (!std::isfinite(p.amplitude) || p.amplitude < 0.0)
        throw std::invalid_argument("terrain: amplitude must be >= 0");
    if (p.octaves < 1 || p.octaves > kMaxTerrainOctaves)
        throw std::invalid_argument("terrain: octaves out of range");
}

}  // namespace

std::shared_ptr<Mesh> make_plane(double size_x, double size_z, int nx, int nz) {
    if (!finite_pos(size_x) || !finite_pos(size_z))
        throw std::invalid_argument("plane: size must be > 0");
    check_grid(nx, nz, "plane");
    return grid_mesh("plane", size_x, size_z, nx, nz, [](double, double) { return 0.0; });
}

std::shared_ptr<Mesh> make_box(const glm::dvec3& size) {
    if (!finite_pos(size.x) || !finite_pos(size.y) || !finite_pos(size.z))
        throw std::invalid_argument("box: size must be > 0");
    auto m = std::make_shared<Mesh>();
    m->name = "box";
    const glm::dvec3 h = 0.5 * size;
    for (int a = 0; a < 3; ++a) {
        for (int s = -1; s <= 1; s += 2) {
            // u x v = s * e_a so the quad (-u-v, +u-v, +u+v, -u+v) is CCW from outside.
            int u = (a + 1) % 3, v = (a + 2) % 3;
            if (s < 0) std::swap(u, v);
            const uint32_t base = uint32_t(m->positions.size());
            const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
            for (int c = 0; c < 4; ++c) {
                glm::dvec3 p(0.0);
                p[a] = s * h[a];
                p[u] = su[c] * h[u];
                p[v] = sv[c] * h[v];
                m->positions.push_back(p);
            }
            m->indices.insert(m->indices.end(),
                              {base, base + 1, base + 2, base, base + 2, base + 3});
        }
    }
    return m;
}

std::shared_ptr<Mesh> make_sphere(double radius, int segments, int rings) {
    if (!finite_pos(radius)) throw std::invalid_argument("sphere: radius must be > 0");
    if (segments < 3 || segments > kMaxSphereSegments || rings < 2 || rings > kMaxSphereRings ||
        2ull * uint64_t(segments) * uint64_t(rings - 1) > kMaxSphereTriangles)
        throw std::invalid_argument("sphere: segments/rings out of range");
    auto m = std::make_shared<Mesh>();
    m->name = "sphere";
    const uint32_t S = uint32_t(segments), R = uint32_t(rings);
    m->positions.reserve(2 + size_t(S) * (R - 1));
    m->positions.emplace_back(0.0, radius, 0.0);  // north pole: vertex 0
    for (uint32_t i = 1; i < R; ++i) {
        const double th = kPi * double(i) / double(R);
        const double y = radius * std::cos(th), rho = radius * std::sin(th);
        for (uint32_t j = 0; j < S; ++j) {
            const double ph = 2.0 * kPi * double(j) / double(S);
            m->positions.emplace_back(rho * std::cos(ph), y, rho * std::sin(ph));
        }
    }
    const uint32_t south = uint32_t(m->positions.size());
    m->positions.emplace_back(0.0, -radius, 0.0);
    auto v = [S](uint32_t i, uint32_t j) { return 1 + (i - 1) * S + (j % S); };  // ring i >= 1
    m->indices.reserve(size_t(6) * S * (R - 1));
    for (uint32_t j = 0; j < S; ++j) m->indices.insert(m->indices.end(), {0u, v(1, j + 1), v(1, j)});
    for (uint32_t i = 1; i + 1 < R; ++i)
        for (uint32_t j = 0; j < S; ++j)
            m->indices.insert(m->indices.end(), {v(i, j), v(i, j + 1), v(i + 1, j), v(i, j + 1),
                                                 v(i + 1, j + 1), v(i + 1, j)});
    for (uint32_t j = 0; j < S; ++j)
        m->indices.insert(m->indices.end(), {v(R - 1, j), v(R - 1, j + 1), south});
    return m;
}

std::shared_ptr<Mesh> make_terrain(const TerrainParams& p) {
    check_terrain(p);
    const auto waves = terrain_waves(p);
    auto m = grid_mesh("terrain", p.size_x, p.size_z, p.nx, p.nz,
                       [&](double x, double z) { return eval_waves(waves, p.amplitude, x, z); });
    return m;
}

double terrain_height(const TerrainParams& p, double x, double z) {
    check_terrain(p);
    return eval_waves(terrain_waves(p), p.amplitude, x, z);
}

std::vector<Draw> make_sphere_field(const SphereFieldParams& p, const RenderState& state,
                                    const std::string& name) {
    if (p.count < 1 || p.count > kMaxSphereFieldCount)
        throw std::invalid_argument("sphere_field: count out of range");
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(p.region_min[a]) || !std::isfinite(p.region_max[a]) ||
            p.region_min[a] > p.region_max[a])
            throw std::invalid_argument("sphere_field: bad region");
    if (!finite_pos(p.radius_min) || !finite_pos(p.radius_max) || p.radius_min > p.radius_max)
        throw std::invalid_argument("sphere_field: bad radius range");
    const SphereFieldMotion& mo = p.motion;
    if (mo.enabled && (!std::isfinite(mo.speed_min) || !std::isfinite(mo.speed_max) || mo.speed_min < 0.0 ||
                       mo.speed_min > mo.speed_max || !(mo.static_fraction >= 0.0 && mo.static_fraction <= 1.0)))
        throw std::invalid_argument("sphere_field: bad motion parameters");
    std::shared_ptr<const Mesh> unit = make_sphere(1.0, p.segments, p.rings);
    Rng rng(0x5fe7e5ull ^ (uint64_t(p.seed) << 21) ^ uint64_t(p.seed));
    Rng mrng(0x3a11e7ull ^ (uint64_t(mo.seed) << 23) ^ (uint64_t(p.seed) << 7) ^ uint64_t(mo.seed));
    std::vector<Draw> out;
    out.reserve(size_t(p.count));
    for (int i = 0; i < p.count; ++i) {
        glm::dvec3 c;
        for (int a = 0; a < 3; ++a) c[a] = rng.uniform(p.region_min[a], p.region_max[a]);
        const double r = rng.uniform(p.radius_min, p.radius_max);
        Draw d;
        d.mesh = unit;
        d.model = glm::scale(glm::translate(glm::dmat4(1.0), c), glm::dvec3(r));
        d.model_close = d.model;
        if (mo.enabled) {
            // Always draw the same number of values per sphere (stable streams).
            const double u_static = mrng.uniform();
            const double speed = mrng.uniform(mo.speed_min, mo.speed_max);
            const double z = mrng.uniform(-1.0, 1.0), ph = mrng.uniform(0.0, 2.0 * kPi);
            glm::dvec3 dir;
            if (mo.planar) {
                dir = glm::dvec3(std::cos(ph), 0.0, std::sin(ph));
            } else {
                const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
                dir = glm::dvec3(rho * std::cos(ph), z, rho * std::sin(ph));
            }
            if (u_static >= mo.static_fraction && speed > 0.0) {
                d.model_close = glm::scale(glm::translate(glm::dmat4(1.0), c + speed * dir), glm::dvec3(r));
                d.rigid_motion = d.model_close != d.model;
            }
        }
        d.state = state;
        d.name = name + "[" + std::to_string(i) + "]";
        out.push_back(std::move(d));
    }
    return out;
}

// ============================================================================
// Surfaces of revolution
// ============================================================================
std::string check_lathe_profile(const std::vector<glm::dvec2>& pr) {
    if (pr.size() < 3) return "needs at least 3 points, got " + std::to_string(pr.size());
    if (pr.size() > kMaxLatheProfile) return "more than " + std::to_string(kMaxLatheProfile) + " points";
    for (size_t i = 0; i < pr.size(); ++i)
        if (!std::isfinite(pr[i].x) || !std::isfinite(pr[i].y)) return "point " + std::to_string(i) + " is not finite";
    if (pr.front().x != 0.0) return "first point must be on the axis (r = 0)";
    if (pr.back().x != 0.0) return "last point must be on the axis (r = 0)";
    for (size_t i = 1; i + 1 < pr.size(); ++i)
        if (!(pr[i].x > 0.0)) return "point " + std::to_string(i) + " must have r > 0";
    for (size_t i = 1; i < pr.size(); ++i)
        if (pr[i] == pr[i - 1]) return "points " + std::to_string(i - 1) + " and " + std::to_string(i) + " coincide";
    return "";
}

std::shared_ptr<Mesh> make_lathe(const std::vector<glm::dvec2>& pr, int segments, const std::string& name) {
    const std::string problem = check_lathe_profile(pr);
    if (!problem.empty()) throw std::invalid_argument("lathe: profile " + problem);
    if (segments < 3 || segments > kMaxLatheSegments) throw std::invalid_argument("lathe: segments out of range");
    if (2ull * uint64_t(segments) * uint64_t(pr.size() - 2) > kMaxSphereTriangles)
        throw std::invalid_argument("lathe: too many triangles");
    auto m = std::make_shared<Mesh>();
    m->name = name;
    const uint32_t S = uint32_t(segments), P = uint32_t(pr.size());
    m->positions.reserve(2 + size_t(S) * (P - 2));
    m->positions.emplace_back(0.0, pr.front().y, 0.0);  // bottom pole: vertex 0
    for (uint32_t i = 1; i + 1 < P; ++i)
        for (uint32_t j = 0; j < S; ++j) {
            const double ph = 2.0 * kPi * double(j) / double(S);
            m->positions.emplace_back(pr[i].x * std::cos(ph), pr[i].y, pr[i].x * std::sin(ph));
        }
    const uint32_t top = uint32_t(m->positions.size());
    m->positions.emplace_back(0.0, pr.back().y, 0.0);
    auto v = [S](uint32_t i, uint32_t j) { return 1 + (i - 1) * S + (j % S); };  // profile point i in [1, P-2]
    m->indices.reserve(size_t(6) * S * (P - 2));
    // Quad (i, j)-(i+1, j+1): walking up the profile is e1, around (+phi) is e2;
    // e1 x e2 points outwards, so (v(i,j), v(i+1,j), v(i,j+1)) is CCW from outside.
    for (uint32_t j = 0; j < S; ++j) m->indices.insert(m->indices.end(), {0u, v(1, j), v(1, j + 1)});
    for (uint32_t i = 1; i + 2 < P; ++i)
        for (uint32_t j = 0; j < S; ++j)
            m->indices.insert(m->indices.end(),
                              {v(i, j), v(i + 1, j), v(i, j + 1), v(i, j + 1), v(i + 1, j), v(i + 1, j + 1)});
    for (uint32_t j = 0; j < S; ++j) m->indices.insert(m->indices.end(), {v(P - 2, j), top, v(P - 2, j + 1)});
    return m;
}

bool parse_chess_piece(const std::string& s, ChessPiece& out) {
    if (s == "pawn") out = ChessPiece::Pawn;
    else if (s == "rook") out = ChessPiece::Rook;
    else if (s == "bishop") out = ChessPiece::Bishop;
    else if (s == "queen") out = ChessPiece::Queen;
    else if (s == "king") out = ChessPiece::King;
    else return false;
    return true;
}

namespace {

// Profile builder in units of the piece's natural height.
struct Profile {
    std::vector<glm::dvec2> pts{glm::dvec2(0.0, 0.0)};
    int detail;
    explicit Profile(int d) : detail(d) {}
    Profile& to(double r, double y) {
        pts.emplace_back(r, y);
        return *this;
    }
    // Arc of the circle (centre (0, cy), radius rad) from angle a0 to a1
    // (degrees from +r towards +y), endpoints included; ends on the axis at 90.
    Profile& arc(double cr, double cy, double rad, double a0, double a1) {
        const int n = std::max(2, detail);
        for (int k = 0; k <= n; ++k) {
            const double a = (a0 + (a1 - a0) * double(k) / double(n)) * (kPi / 180.0);
            double r = cr + rad * std::cos(a);
            if (k == n && a1 == 90.0 && cr == 0.0) r = 0.0;
            pts.emplace_back(std::max(0.0, r), cy + rad * std::sin(a));
        }
        return *this;
    }
    // Base common to all pieces: foot disc, bevels and a rounded plinth.
    Profile& base(double r) {
        to(r, 0.0).to(r, 0.045).to(0.93 * r, 0.07).arc(0.78 * r, 0.1, 0.12 * r, -30.0, 90.0);
        return *this;
    }
};

}  // namespace

std::vector<glm::dvec2> chess_profile(ChessPiece piece, double height, int detail) {
    if (!finite_pos(height)) throw std::invalid_argument("chess_piece: height must be > 0");
    if (detail < 1 || detail > kMaxChessDetail) throw std::invalid_argument("chess_piece: detail out of range");
    Profile p(detail);
    switch (piece) {
        case ChessPiece::Pawn:
            p.base(0.36).to(0.2, 0.22).to(0.13, 0.45).to(0.22, 0.5).to(0.22, 0.535).to(0.11, 0.565);
            p.arc(0.0, 0.75, 0.2, -58.0, 90.0);  // head
            break;
        case ChessPiece::Rook:
            p.base(0.4).to(0.26, 0.24).to(0.22, 0.68).to(0.3, 0.74).to(0.3, 1.0).to(0.2, 1.0).to(0.2, 0.9).to(0.0, 0.9);
            break;
        case ChessPiece::Bishop:
            p.base(0.38).to(0.22, 0.24).to(0.12, 0.58).to(0.22, 0.62).to(0.22, 0.65).to(0.12, 0.68);
            p.to(0.17, 0.74).to(0.2, 0.82).to(0.185, 0.92).to(0.14, 1.0).to(0.08, 1.06).to(0.03, 1.09);
            p.arc(0.0, 1.14, 0.055, -60.0, 90.0);  // ball
            break;
        case ChessPiece::Queen:
            p.base(0.44).to(0.27, 0.26).to(0.15, 0.82).to(0.27, 0.88).to(0.27, 0.92).to(0.16, 0.95);
            p.to(0.2, 1.02).to(0.29, 1.14).to(0.27, 1.17).to(0.15, 1.17).to(0.12, 1.22).to(0.05, 1.26);
            p.arc(0.0, 1.31, 0.06, -60.0, 90.0);  // ball
            break;
        case ChessPiece::King:
            p.base(0.45).to(0.28, 0.27).to(0.16, 0.9).to(0.28, 0.96).to(0.28, 1.0).to(0.17, 1.03);
            p.to(0.22, 1.1).to(0.27, 1.2).to(0.25, 1.23).to(0.09, 1.25).to(0.09, 1.33).to(0.16, 1.33);
            p.to(0.16, 1.38).to(0.09, 1.38).to(0.09, 1.48).to(0.0, 1.48);  // cross block
            break;
    }
    std::vector<glm::dvec2>& v = p.pts;
    // Drop coincident neighbours (arc joints) and scale to the height.
    std::vector<glm::dvec2> out;
    double top = 0.0;
    for (const auto& q : v) top = std::max(top, q.y);
    for (const auto& q : v) {
        const glm::dvec2 s(q.x * height / top, q.y * height / top);
        if (out.empty() || glm::length(s - out.back()) > 1e-12 * height) out.push_back(s);
    }
    out.back().x = 0.0;
    return out;
}

std::shared_ptr<Mesh> make_chess_piece(ChessPiece piece, double height, int segments, int detail) {
    static const char* names[] = {"pawn", "rook", "bishop", "queen", "king"};
    return make_lathe(chess_profile(piece, height, detail), segments, names[int(piece)]);
}

// ============================================================================
// Deformers
// ============================================================================
std::shared_ptr<Mesh> apply_deform(const Mesh& m, const Deform& d) {
    if (d.axis < 0 || d.axis > 2 || d.toward < 0 || d.toward > 2 || d.toward == d.axis)
        throw std::invalid_argument("deform: bad axes");
    if (!std::isfinite(d.angle_rad)) throw std::invalid_argument("deform: angle must be finite");
    const int a = d.axis;
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (const auto& p : m.positions) lo = std::min(lo, p[a]), hi = std::max(hi, p[a]);
    const double L = hi - lo;
    if (!(L > 0.0)) throw std::invalid_argument("deform: the mesh has no extent along the deform axis");
    auto out = std::make_shared<Mesh>();
    out->name = m.name;
    out->indices = m.indices;
    out->positions = m.positions;
    if (d.angle_rad == 0.0) return out;
    const int b = (a + 1) % 3, c = (a + 2) % 3;  // cyclic: right-handed rotation about a takes b to c
    for (auto& p : out->positions) {
        const double s = (p[a] - lo) / L, phi = d.angle_rad * s;
        if (d.type == DeformType::Twist) {
            const double cb = p[b], cc = p[c];
            p[b] = cb * std::cos(phi) - cc * std::sin(phi);
            p[c] = cb * std::sin(phi) + cc * std::cos(phi);
        } else {
            // Spine along a from lo, bending towards +t around the centre (t = R, a = lo).
            const int t = d.toward;
            const double R = L / d.angle_rad, x = p[t];
            p[t] = R - (R - x) * std::cos(phi);
            p[a] = lo + (R - x) * std::sin(phi);
        }
    }
    return out;
}

// ============================================================================
// Skinned tube
// ============================================================================
namespace {

void check_tube(const SkinnedTubeParams& p) {
    if (!finite_pos(p.length) || !finite_pos(p.radius)) throw std::invalid_argument("skinned_tube: length, radius > 0");
    if (!(p.taper >= 0.0 && p.taper < 1.0)) throw std::invalid_argument("skinned_tube: taper in [0, 1)");
    if (p.segments < 3 || p.segments > kMaxLatheSegments || p.rings < 1 || p.rings > 4096)
        throw std::invalid_argument("skinned_tube: segments/rings out of range");
    if (2ull * uint64_t(p.segments) * uint64_t(p.rings + 1) > kMaxSphereTriangles)
        throw std::invalid_argument("skinned_tube: too many triangles");
    if (p.bones < 1 || p.bones > kMaxTubeBones) throw std::invalid_argument("skinned_tube: bones out of range");
    if (!(p.blend > 0.0 && p.blend <= 1.0)) throw std::invalid_argument("skinned_tube: blend in (0, 1]");
    if (!(glm::length(p.bend_axis) > 0.0) || !std::isfinite(glm::length(p.bend_axis)))
        throw std::invalid_argument("skinned_tube: bend_axis must be non-zero");
}

double smoothstep01(double x) {
    x = std::min(1.0, std::max(0.0, x));
    return x * x * (3.0 - 2.0 * x);
}

}  // namespace

std::shared_ptr<Mesh> make_skinned_tube_rest(const SkinnedTubeParams& p) {
    check_tube(p);
    std::vector<glm::dvec2> prof;
    prof.emplace_back(0.0, 0.0);
    for (int i = 0; i <= p.rings; ++i) {
        const double s = double(i) / double(p.rings);
        // Tapered, with a gentle bulge in the middle of each bone (muscle-like).
        const double bulge = 1.0 + 0.06 * std::sin(kPi * std::fmod(s * p.bones, 1.0));
        prof.emplace_back(p.radius * (1.0 - p.taper * s) * bulge, p.length * s);
    }
    prof.emplace_back(0.0, p.length);
    return make_lathe(prof, p.segments, "skinned_tube");
}

std::vector<double> skinned_tube_weights(const SkinnedTubeParams& p, double y) {
    const int nb = p.bones;
    const double bl = p.length / nb, h = 0.5 * p.blend * bl;
    // s_k: how far past joint k (k = 1..nb-1) the vertex is, smoothly.
    std::vector<double> w(size_t(nb), 0.0);
    double reach = 1.0;  // product of s_1..s_b
    for (int b = 0; b < nb; ++b) {
        if (b > 0) reach *= smoothstep01((y - (b * bl - h)) / (2.0 * h));
        const double next = (b + 1 < nb) ? smoothstep01((y - ((b + 1) * bl - h)) / (2.0 * h)) : 0.0;
        w[size_t(b)] = reach * (1.0 - next);
    }
    double sum = 0.0;
    for (double x : w) sum += x;
    for (double& x : w) x /= sum;
    return w;
}

std::vector<glm::dmat4> skinned_tube_bones(const SkinnedTubeParams& p, const std::vector<double>& pose_deg) {
    check_tube(p);
    if (pose_deg.size() != size_t(p.bones)) throw std::invalid_argument("skinned_tube: pose needs one angle per bone");
    const glm::dvec3 axis = glm::normalize(p.bend_axis);
    const double bl = p.length / p.bones;
    std::vector<glm::dmat4> M(size_t(p.bones));
    glm::dmat4 acc(1.0);
    for (int b = 0; b < p.bones; ++b) {
        if (!std::isfinite(pose_deg[size_t(b)])) throw std::invalid_argument("skinned_tube: pose not finite");
        const glm::dvec3 j(0.0, b * bl, 0.0);
        const glm::dmat4 local = glm::translate(glm::dmat4(1.0), j) *
                                 glm::rotate(glm::dmat4(1.0), pose_deg[size_t(b)] * (kPi / 180.0), axis) *
                                 glm::translate(glm::dmat4(1.0), -j);
        acc = acc * local;
        M[size_t(b)] = acc;
    }
    return M;
}

std::shared_ptr<Mesh> pose_skinned_tube(const SkinnedTubeParams& p, const Mesh& rest,
                                        const std::vector<double>& pose_deg) {
    const std::vector<glm::dmat4> M = skinned_tube_bones(p, pose_deg);
    auto out = std::make_shared<Mesh>();
    out->name = rest.name;
    out->indices = rest.indices;
    out->positions.resize(rest.positions.size());
    std::vector<uint32_t> J(size_t(p.bones));
    for (int b = 0; b < p.bones; ++b) J[size_t(b)] = uint32_t(b);
    for (size_t i = 0; i < rest.positions.size(); ++i) {
        const std::vector<double> w = skinned_tube_weights(p, rest.positions[i].y);
        out->positions[i] = anim::skin_point(rest.positions[i], J.data(), w.data(), w.size(), M);
    }
    return out;
}

}  // namespace procedural
}  // namespace stochz
