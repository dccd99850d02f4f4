// Deterministic procedural geometry for scene JSON objects of "type" plane/grid,
// box, sphere, terrain, sphere_field, lathe, chess_piece and skinned_tube, and
// the per-vertex motion of deformers (twist, bend). Plain C++ (no SystemC).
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

// Per-sphere rigid motion over the shutter: each sphere is static with
// probability static_fraction, else it moves by speed (uniform in
// [speed_min, speed_max], world units over the whole shutter interval) along a
// direction uniform on the unit sphere (planar: on the unit circle of XZ).
// Drawn from its own RNG, so enabling motion does not move the spheres at
// shutter open.
struct SphereFieldMotion {
    bool enabled = false;
    double speed_min = 0.0, speed_max = 0.0;  // 0 <= min <= max
    double static_fraction = 0.0;             // [0, 1]
    bool planar = false;
    uint32_t seed = 1;
};

struct SphereFieldParams {
    int count = 16;                       // 1..kMaxSphereFieldCount
    uint32_t seed = 1;
    glm::dvec3 region_min{-10, 0, -10};   // sphere centres uniform in this box
    glm::dvec3 region_max{10, 2, 10};
    double radius_min = 0.5, radius_max = 1.0;  // 0 < min <= max
    int segments = 16, rings = 8;
    SphereFieldMotion motion;
};

// `count` spheres sharing one unit-sphere mesh, one Draw each (model =
// translate(centre) * scale(radius); with motion, model_close =
// translate(centre + displacement) * scale(radius)); names are name + "[i]".
std::vector<Draw> make_sphere_field(const SphereFieldParams& p, const RenderState& state,
                                    const std::string& name);

// ---- surfaces of revolution -------------------------------------------------
constexpr int kMaxLatheSegments = 4096;
constexpr size_t kMaxLatheProfile = 4096;
constexpr int kMaxChessDetail = 256;

// Revolves the (r, y) profile about the +y axis in `segments` (3..4096)
// steps. The profile runs from a point on the axis (r == 0) at the bottom,
// through points with r > 0, to a point on the axis at the top, walking
// counter-clockwise around the solid's cross-section in the (r, y)
// half-plane (outward normals). 2 * segments * (P - 2) triangles for P
// profile points (closed surface, one vertex at each pole).
std::shared_ptr<Mesh> make_lathe(const std::vector<glm::dvec2>& profile, int segments,
                                 const std::string& name = "lathe");
// Empty string when the profile is usable by make_lathe, else the problem.
std::string check_lathe_profile(const std::vector<glm::dvec2>& profile);

enum class ChessPiece { Pawn, Rook, Bishop, Queen, King };
bool parse_chess_piece(const std::string& s, ChessPiece& out);  // "pawn", "rook", ...
// Profile of a Staunton-like piece standing on y = 0, scaled to `height`;
// arcs (heads, balls) use `detail` (1..256) points each.
std::vector<glm::dvec2> chess_profile(ChessPiece piece, double height, int detail);
std::shared_ptr<Mesh> make_chess_piece(ChessPiece piece, double height, int segments, int detail);

// ---- deformers (per-vertex motion) ---------------------------------------------
enum class DeformType { Twist, Bend };
struct Deform {
    DeformType type = DeformType::Twist;
    double angle_rad = 0.0;  // total twist / bend over the mesh's extent along `axis`
    int axis = 1;            // 0 x, 1 y, 2 z: twist axis / bend spine (line through the origin)
    int toward = 0;          // bend: the spine bends towards +toward (!= axis) for angle > 0
};
// The deformed copy of `m` (same vertex count and indices). Parameter s =
// (p[axis] - lo) / (hi - lo) over the mesh's bounds along the axis:
//   twist: rotation about the axis line by angle * s (right-handed);
//   bend:  the spine (axis line) becomes a circular arc of the same length
//          turning by `angle` in total, towards +toward.
// Throws std::invalid_argument when the mesh has no extent along the axis.
std::shared_ptr<Mesh> apply_deform(const Mesh& m, const Deform& d);

// ---- skinned tube (dense mesh, per-vertex motion) ----------------------------------
constexpr int kMaxTubeBones = 8;
struct SkinnedTubeParams {
    double length = 4.0;     // along +y from the origin
    double radius = 0.4;     // at the base
    double taper = 0.3;      // radius at the tip = radius * (1 - taper); [0, 1)
    int segments = 64;       // around (3..4096)
    int rings = 64;          // along the length (1..4096)
    int bones = 3;           // 1..kMaxTubeBones equal bones along y, chained
    double blend = 0.5;      // (0, 1]: fraction of a bone length over which two bones blend
    glm::dvec3 bend_axis{0.0, 0.0, 1.0};  // joints rotate about this axis (non-zero)
};
// 2 * segments * (rings + 1) triangles (capped lathe of the tapered profile).
std::shared_ptr<Mesh> make_skinned_tube_rest(const SkinnedTubeParams& p);
// Bone weights of a rest vertex at height y (bones entries, sum 1, at most
// two non-zero): smoothstep blends centred on each joint.
std::vector<double> skinned_tube_weights(const SkinnedTubeParams& p, double y);
// Bone skinning matrices for joint angles pose_deg (one per bone: bone b
// turns about bend_axis through its base joint (0, b * length / bones, 0),
// children follow their parents).
std::vector<glm::dmat4> skinned_tube_bones(const SkinnedTubeParams& p, const std::vector<double>& pose_deg);
// The rest mesh linear-blend skinned into the pose (same indices).
std::shared_ptr<Mesh> pose_skinned_tube(const SkinnedTubeParams& p, const Mesh& rest,
                                        const std::vector<double>& pose_deg);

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
