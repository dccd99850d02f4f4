// Scene description handed to the geometry front end: meshes placed by their
// world matrices, a camera, the frame size and per-draw render state.
// Loaders (scene JSON, glTF 2.0, procedural generators) produce this; they
// validate everything they read and throw InputError naming file and field.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "render_state.h"

namespace stochz {

// Object-space triangle list. Indices are validated: every index < positions.size().
struct Mesh {
    std::string name;
    std::vector<glm::dvec3> positions;
    std::vector<uint32_t> indices;  // 3 per triangle
    size_t triangle_count() const { return indices.size() / 3; }
};

// Thin lens (thesis Eq. 10-12). A pinhole camera has aperture_radius 0.
struct Lens {
    double aperture_radius = 0.0;  // world units (focal_length / (2 f-number))
    double focus_distance = 0.0;   // view-space distance of the plane in focus; > 0 when aperture > 0
    double aspect = 1.0;           // vertical / horizontal lens radius
    bool defocus() const { return aperture_radius > 0.0; }
};

// A camera in the Direct3D clip convention of CONTRACT.md: visible when
// 0 <= z <= w, d = z/w. proj is built by make_perspective_d3d below.
// `view` is the pose at shutter open, `view_close` at shutter close (equal
// for a still camera); proj and the lens stay fixed over the shutter.
struct Camera {
    glm::dmat4 view{1.0};
    glm::dmat4 proj{1.0};
    double znear = 0.1;
    double zfar = 0.0;  // 0 = infinite far plane
    double yfov_rad = 0.8;
    glm::dmat4 view_close{1.0};
    bool moving = false;  // view_close != view
    Lens lens;
};

// One draw call: a mesh instance with its world matrix and render state.
// Motion over the shutter: `model` / `mesh` hold the state at shutter open,
// `model_close` / `mesh_close` at shutter close. mesh_close (same vertex
// count, same indices) carries per-vertex motion (skins, morph targets,
// deformers); null means the open positions. Linear clip-space motion in
// between (CONTRACT.md).
struct Draw {
    std::shared_ptr<const Mesh> mesh;
    glm::dmat4 model{1.0};
    RenderState state;
    ShaderState shader;  // fragment shader render state (Fig. 13 path)
    std::string name;
    glm::dmat4 model_close{1.0};
    bool rigid_motion = false;                 // model_close != model
    std::shared_ptr<const Mesh> mesh_close;    // per-vertex motion, or null
    bool moving() const { return rigid_motion || mesh_close != nullptr; }
};

struct Scene {
    std::string name;
    std::string source;  // file it came from ("<embedded>" for the default)
    int width = 640;
    int height = 360;
    Camera camera;
    std::vector<Draw> draws;  // API order
    double shutter_open = 0.0, shutter_close = 0.0;  // animation time (s) the shutter spans

    bool has_motion() const {
        if (camera.moving) return true;
        for (const auto& d : draws)
            if (d.moving()) return true;
        return false;
    }
    bool has_defocus() const { return camera.lens.defocus(); }

    // Per-draw shader state, indexed by draw (TriangleSetup::draw).
    std::vector<ShaderState> shader_states() const {
        std::vector<ShaderState> v;
        v.reserve(draws.size());
        for (const auto& d : draws) v.push_back(d.shader);
        return v;
    }

    size_t triangle_count() const {
        size_t n = 0;
        for (const auto& d : draws) n += d.mesh->triangle_count();
        return n;
    }
};

// Perspective projection mapping view-space depth to D3D clip z in [0, w]
// (right-handed view space looking down -z, as glTF). zfar == 0: infinite.
glm::dmat4 make_perspective_d3d(double yfov_rad, double aspect, double znear, double zfar);

// View matrix from eye/target/up (right-handed, camera looks down -z).
glm::dmat4 make_look_at(const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up);

// Load a scene JSON (.json) or a bare glTF 2.0 file (.gltf/.glb, default camera
// framing the bounds unless the file has a camera). Throws InputError.
Scene load_scene_file(const std::string& path);

// The same with the shutter at [open, close] (animation seconds) instead of
// the file's own: its glTF animations are evaluated there (a bare .gltf/.glb,
// or the glTF objects of a scene JSON). One frame of an animation sequence.
Scene load_scene_file_at(const std::string& path, double shutter_open, double shutter_close);

// Parse scene JSON text; base_dir resolves relative asset paths, file names the
// source in error messages.
Scene load_scene_json_text(const std::string& text, const std::string& base_dir,
                           const std::string& file);

// The small scene embedded in the binary (used when run has no --scene).
Scene default_scene();
const char* default_scene_json();

}  // namespace stochz
