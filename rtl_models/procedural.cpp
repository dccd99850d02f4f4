#include "procedural.h"

#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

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
    std::shared_ptr<const Mesh> unit = make_sphere(1.0, p.segments, p.rings);
    Rng rng(0x5fe7e5ull ^ (uint64_t(p.seed) << 21) ^ uint64_t(p.seed));
    std::vector<Draw> out;
    out.reserve(size_t(p.count));
    for (int i = 0; i < p.count; ++i) {
        glm::dvec3 c;
        for (int a = 0; a < 3; ++a) c[a] = rng.uniform(p.region_min[a], p.region_max[a]);
        const double r = rng.uniform(p.radius_min, p.radius_max);
        Draw d;
        d.mesh = unit;
        d.model = glm::scale(glm::translate(glm::dmat4(1.0), c), glm::dvec3(r));
        d.state = state;
        d.name = name + "[" + std::to_string(i) + "]";
        out.push_back(std::move(d));
    }
    return out;
}

}  // namespace procedural
}  // namespace stochz
