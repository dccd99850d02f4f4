// Deterministic procedural geometry for scene JSON objects of "type" plane/grid,
// box, sphere, terrain and sphere_field. Plain C++ (no SystemC).
//
// Conventions: right-handed, +y up. Triangles are counter-clockwise when seen
// from outside (front faces), i.e. (b-a)x(c-a) points outwards, as in glTF.
// Results depend only on the parameters (own RNG, no std:: distributions), so
// the same JSON gives bit-identical meshes on every run of the same build.
// Out-of-range parameters throw std::invalid_argument; the scene JSON loader
// checks the limits below first and reports InputError naming the field.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene.h"

namespace stochz {
namespace procedural {

constexpr int kMaxGridSubdiv = 4096;                 // per axis (plane, terrain)
constexpr uint64_t kMaxGridQuads = 4u * 1024 * 1024;  // nx * nz (plane, terrain)
constexpr int kMaxSphereSegments = 4096;
constexpr int kMaxSphereRings = 4096;
constexpr uint64_t kMaxSphereTriangles = 4u * 1024 * 1024;
constexpr int kMaxSphereFieldCount = 100000;
constexpr int kMaxTerrainOctaves = 16;

// Square grid in the XZ plane at y = 0, centred on the origin, facing +y.
// size_x, size_z > 0; 1 <= nx, nz <= kMaxGridSubdiv. 2*nx*nz triangles.
std::shared_ptr<Mesh> make_plane(double size_x, double size_z, int nx, int nz);

// Axis-aligned box centred on the origin with edge lengths size (> 0). 12 triangles.
std::shared_ptr<Mesh> make_box(const glm::dvec3& size);

// UV sphere centred on the origin: poles on the y axis, `segments` (>= 3)
// around, `rings` (>= 2) from pole to pole. 2*segments*(rings-1) triangles.
std::shared_ptr<Mesh> make_sphere(double radius, int segments, int rings);

struct TerrainParams {
    double size_x = 100.0, size_z = 100.0;  // extent in XZ, centred on the origin
    int nx = 64, nz = 64;                   // quads per axis
    double amplitude = 5.0;                 // peak height (>= 0)
    uint32_t seed = 1;
    int octaves = 4;                        // 1..kMaxTerrainOctaves sine layers
};

// Heightfield grid: (nx+1)*(nz+1) vertices, 2*nx*nz triangles, facing +y.
std::shared_ptr<Mesh> make_terrain(const TerrainParams& p);

// Height of make_terrain's surface at (x, z) (exact at grid vertices).
double terrain_height(const TerrainParams& p, double x, double z);

struct SphereFieldParams {
    int count = 16;                       // 1..kMaxSphereFieldCount
    uint32_t seed = 1;
    glm::dvec3 region_min{-10, 0, -10};   // sphere centres uniform in this box
    glm::dvec3 region_max{10, 2, 10};
    double radius_min = 0.5, radius_max = 1.0;  // 0 < min <= max
    int segments = 16, rings = 8;
};

// `count` spheres sharing one unit-sphere mesh, one Draw each (model =
// translate(centre) * scale(radius)); names are name + "[i]".
std::vector<Draw> make_sphere_field(const SphereFieldParams& p, const RenderState& state,
                                    const std::string& name);

// Small deterministic RNG (splitmix64) used by the generators.
struct Rng {
    uint64_t s;
    explicit Rng(uint64_t seed) : s(seed) {}
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0,1)
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

}  // namespace procedural
}  // namespace stochz
