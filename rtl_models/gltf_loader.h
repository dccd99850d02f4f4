// glTF 2.0 loader (.gltf and .glb) on top of tinygltf 2.7, plus small helpers
// shared by the scene loaders (scene.cpp, scene_json.cpp). Plain C++.
//
// tinygltf accepts many malformed files silently, so everything we use is
// validated here: JSON types of the core schema, every index reference,
// accessor/bufferView/buffer byte ranges and strides, component types, sparse
// accessors, index values < vertex count, finite positions, node cycles,
// camera parameters. Every problem throws InputError with one line naming the
// file and the field, e.g.
//   "x.gltf: meshes[0].primitives[1].indices: index 17 >= vertex count 8 (...)"
//
// Supported: TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN (converted to lists,
// strip winding alternation per spec), indexed and non-indexed; POINTS/LINES
// primitives are skipped. POSITION as VEC3 FLOAT, or (KHR_mesh_quantization)
// VEC3 BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT, normalized or not. Sparse
// accessors. Node matrix or T*R*S. Meshes instanced under several nodes share
// one Mesh per primitive. Perspective cameras. Not supported (InputError):
// orthographic cameras (when selected), KHR_draco_mesh_compression,
// EXT_meshopt_compression, EXT_mesh_gpu_instancing. Ignored: materials except
// doubleSided, attributes other than POSITION / JOINTS_n / WEIGHTS_n.
//
// Animation (tinygltf evaluates none of it; see animation.h for the maths):
// the selected animations' channels (translation, rotation, scale, weights;
// LINEAR / STEP / CUBICSPLINE) are evaluated at options.time_open and
// options.time_close. Morph targets (POSITION deltas weighted by the node's
// weights, else the mesh's, else the animated weights) are applied first,
// then skins (joint world matrices * inverseBindMatrices, JOINTS_n/WEIGHTS_n
// sets, weights normalised; the skinned node's own transform is ignored per
// spec). Each Draw then holds the state at shutter open in mesh/model and at
// shutter close in mesh_close/model_close (Scene.h):
//   - rigid nodes: shared mesh, model = root * world(open),
//     model_close = root_close * world(close);
//   - morphed, unskinned: per-instance meshes in the node's object space,
//     models as for rigid nodes;
//   - skinned: per-instance meshes in glTF scene space, model = root,
//     model_close = root_close.
// mesh_close is null and rigid_motion false unless something really moves
// (exact comparison), so a static file gives static draws.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include "errors.h"
#include "scene.h"

namespace stochz {

constexpr int kAllAnimations = -1;  // GltfOptions::animation: play every animation
constexpr int kNoAnimation = -2;    // GltfOptions::animation: static file pose

struct GltfOptions {
    glm::dmat4 root{1.0};        // applied on top of every node's world matrix (shutter open)
    std::optional<glm::dmat4> root_close;  // root at shutter close (default: root)
    RenderState state;           // compare and depth_write for every draw
    bool cull_override = false;  // true: state.cull for every draw; false: cull
                                 // None for doubleSided materials, Back otherwise
    std::string name_prefix;     // prefix of Draw::name (default: file stem)
    double time_open = 0.0;      // animation time (s) at shutter open
    double time_close = 0.0;     // animation time (s) at shutter close (>= time_open)
    int animation = kAllAnimations;  // index into animations[], or kAll/kNoAnimation
    std::string animation_name;  // non-empty: select the animation of this name instead
};

// A node carrying a camera, in scene traversal order.
struct GltfCameraNode {
    int camera = -1;            // index into the file's cameras[]
    int node = -1;              // index into nodes[]
    glm::dmat4 world{1.0};      // options.root * node world matrix at shutter open
    glm::dmat4 world_close{1.0};  // options.root_close * node world matrix at shutter close
    bool orthographic = false;
    double yfov = 0.0;          // radians (perspective only)
    double aspect_ratio = 0.0;  // 0 = not given (use the frame's width/height)
    double znear = 0.0;
    double zfar = 0.0;          // 0 = infinite
};

struct GltfResult {
    size_t draws_added = 0;
    size_t triangles_added = 0;
    std::vector<GltfCameraNode> cameras;  // camera nodes in traversal order
    size_t camera_count = 0;              // size of the file's cameras[]
    std::vector<std::string> animation_names;  // one per animations[] entry ("" if unnamed)
    std::vector<int> animations_applied;  // indices of the animations evaluated
    size_t moving_draws = 0;              // draws with rigid_motion or mesh_close
    std::vector<std::string> warnings;    // tinygltf warnings, one line each
};

// Thrown by append_gltf when options.animation / animation_name select no
// animation of the file (detail: the problem without the file prefix), so a
// scene loader can name its own key.
struct GltfOptionError : InputError {
    GltfOptionError(const std::string& file, const std::string& detail_)
        : InputError(input_error(file, "animations", detail_)), detail(detail_) {}
    std::string detail;
};

// Load `path` (.gltf or .glb; the format is detected from the content) and
// append one Draw per triangle primitive per node instance to scene.draws.
// Throws InputError (message starts with `path`).
GltfResult append_gltf(const std::string& path, const GltfOptions& options, Scene& scene);

// The brief's convenience form: cull from materials, state's compare/write;
// *camera_out = the first camera node in traversal (has_camera_out = whether
// there is one), with `aspect` used when the camera gives no aspectRatio.
void append_gltf(const std::string& path, const glm::dmat4& root, const RenderState& state,
                 Scene& scene, bool* has_camera_out, Camera* camera_out, double aspect);

// Camera for a glTF camera node: view = inverse of the (scale-free) world
// matrix (view_close from world_close; moving when they differ),
// proj = make_perspective_d3d(yfov, aspectRatio or aspect, znear, zfar).
// Orthographic: InputError "... not supported". `file` names errors.
Camera make_gltf_camera(const GltfCameraNode& cam, double aspect, const std::string& file);

// ---- helpers shared by the scene loaders -------------------------------------

// Camera framing the world-space bounds of all draws: looks at the bbox centre
// from `direction` (normalised), at the distance where the bounding sphere
// fits the smaller of the vertical/horizontal field of view (+5%).
// InputError if the scene has no triangles. `file` names errors.
Camera auto_frame_camera(const Scene& scene, double aspect, const std::string& file,
                         double yfov_rad = 0.7853981633974483,
                         const glm::dvec3& direction = glm::dvec3(1.0, 0.8, 1.6));

// World-space axis-aligned bounds of all draws over the shutter (corners of
// each mesh's local bounds transformed by its model matrix, and of mesh_close
// or mesh by model_close). Returns false if no triangles.
bool scene_bounds(const Scene& scene, glm::dvec3& lo, glm::dvec3& hi);

namespace loader_detail {

constexpr size_t kMaxSceneTriangles = size_t(1) << 26;   // 67M triangles per scene
constexpr size_t kMaxNodeInstances = 1000000;            // node visits per glTF

// Whole file as bytes (regular files up to max_bytes). InputError on failure.
std::string read_file(const std::string& path, size_t max_bytes);

// Parse JSON rejecting duplicate keys and nesting deeper than 64 levels.
// InputError "file: JSON syntax error at line L, column C: ..." (one line).
nlohmann::json parse_json_strict(const std::string& text, const std::string& file);

// Collapse whitespace runs containing newlines to "; " (one-line messages).
std::string one_line(const std::string& s);

std::string file_stem(const std::string& path);
std::string dir_name(const std::string& path);            // "" if none
std::string join_path(const std::string& dir, const std::string& rel);  // rel if absolute
std::string lower_ext(const std::string& path);           // ".json", "" if none

}  // namespace loader_detail
}  // namespace stochz
