// Camera math, scene file dispatch and the embedded default scene.
#include "scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

#include "errors.h"
#include "json_util.h"
#include "gltf_loader.h"

namespace stochz {

glm::dmat4 make_perspective_d3d(double yfov_rad, double aspect, double znear, double zfar) {
    if (!(yfov_rad > 0.0 && yfov_rad < 3.141592653589793) || !(aspect > 0.0) || !std::isfinite(aspect) ||
        !(znear > 0.0) || !std::isfinite(znear) || !(zfar == 0.0 || (zfar > znear && std::isfinite(zfar))))
        throw std::invalid_argument("make_perspective_d3d: bad parameters");
    const double f = 1.0 / std::tan(0.5 * yfov_rad);
    glm::dmat4 p(0.0);  // p[column][row]
    p[0][0] = f / aspect;
    p[1][1] = f;
    p[2][3] = -1.0;  // w = -z_view
    if (zfar == 0.0) {
        // z = -z_view - n: d = 1 - n/dist, 0 at the near plane, -> 1 at infinity
        p[2][2] = -1.0;
        p[3][2] = -znear;
    } else {
        // z = (f*z_view + ... ): d = 0 at dist = n, 1 at dist = f
        p[2][2] = zfar / (znear - zfar);
        p[3][2] = znear * zfar / (znear - zfar);
    }
    return p;
}

glm::dmat4 make_look_at(const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up) {
    const glm::dvec3 f = target - eye;
    if (!(glm::length(f) > 0.0)) throw std::invalid_argument("make_look_at: eye == target");
    if (!(glm::length(glm::cross(glm::normalize(f), up)) > 1e-9))
        throw std::invalid_argument("make_look_at: up parallel to the view direction");
    return glm::lookAtRH(eye, target, up);
}

namespace {

Scene load_bare_gltf(const std::string& path, double open = 0.0, double close = 0.0) {
    Scene s;
    s.name = loader_detail::file_stem(path);
    s.source = path;
    s.width = 800;
    s.height = 600;
    const double aspect = double(s.width) / double(s.height);
    GltfOptions opt;
    opt.time_open = s.shutter_open = open;
    opt.time_close = s.shutter_close = close;
    const GltfResult r = append_gltf(path, opt, s);
    if (s.draws.empty()) throw input_error(path, "", "no triangle geometry in the scene");
    if (!r.cameras.empty()) {
        // A camera with aspectRatio: keep the height, match the width to it.
        const GltfCameraNode& c = r.cameras.front();
        if (!c.orthographic && c.aspect_ratio > 0.0)
            s.width = int(std::min(16384.0, std::max(1.0, std::round(s.height * c.aspect_ratio))));
        s.camera = make_gltf_camera(c, double(s.width) / double(s.height), path);
    } else
        s.camera = auto_frame_camera(s, aspect, path);
    return s;
}

}  // namespace

Scene load_scene_file(const std::string& path) {
    const std::string ext = loader_detail::lower_ext(path);
    if (ext == ".json") {
        const std::string text = loader_detail::read_file(path, size_t(64) << 20);
        return load_scene_json_text(text, loader_detail::dir_name(path), path);
    }
    if (ext == ".gltf" || ext == ".glb") return load_bare_gltf(path);
    throw input_error(path, "", "unknown scene file extension \"" + ext + "\" (expected .json, .gltf or .glb)");
}

Scene load_scene_file_at(const std::string& path, double open, double close) {
    if (!(std::isfinite(open) && std::isfinite(close) && close >= open))
        throw input_error(path, "shutter", "open and close must be finite, close >= open");
    const std::string ext = loader_detail::lower_ext(path);
    if (ext == ".gltf" || ext == ".glb") return load_bare_gltf(path, open, close);
    if (ext != ".json") return load_scene_file(path);  // the usual error
    const std::string text = loader_detail::read_file(path, size_t(64) << 20);
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return load_scene_json_text(text, loader_detail::dir_name(path), path);
    j["shutter"] = {{"open", open}, {"close", close}};
    return load_scene_json_text(j.dump(), loader_detail::dir_name(path), path);
}

const char* default_scene_json() {
    // Keep identical to scenes/default.json (a unit test checks).
    return R"JSON({
  "name": "default",
  "description": "Ground plane, two boxes, a slab and three spheres; sphere_a cuts into box_a, sphere_b sinks into the ground, the slab (cull none) crosses in front.",
  "width": 320,
  "height": 180,
  "camera": {
    "position": [0.0, 4.5, 11.0],
    "target": [0.0, 0.8, 0.0],
    "up": [0.0, 1.0, 0.0],
    "yfov_deg": 45.0,
    "znear": 0.5,
    "zfar": 60.0
  },
  "objects": [
    {"name": "ground", "type": "plane", "size": 24.0, "subdivisions": 16},
    {"name": "box_a", "type": "box", "size": [2.0, 2.0, 2.0],
     "transform": {"translate": [-2.5, 1.0, 0.0], "rotate_deg": [0.0, 30.0, 0.0]}},
    {"name": "box_tall", "type": "box", "size": [1.0, 4.0, 1.0],
     "transform": {"translate": [2.8, 2.0, -2.0]}},
    {"name": "sphere_a", "type": "sphere", "radius": 1.3, "segments": 32, "rings": 16,
     "transform": {"translate": [-1.3, 1.1, 0.9]}},
    {"name": "sphere_b", "type": "sphere", "radius": 1.0, "segments": 24, "rings": 12,
     "transform": {"translate": [1.6, 0.4, 1.6]}},
    {"name": "sphere_c", "type": "sphere", "radius": 2.0, "segments": 32, "rings": 16,
     "transform": {"translate": [0.5, 2.0, -5.0]}},
    {"name": "slab", "type": "box", "size": [6.0, 0.3, 1.5],
     "transform": {"translate": [0.0, 0.9, 3.2], "rotate_deg": [0.0, 0.0, 8.0]},
     "state": {"cull": "none"}}
  ]
}
)JSON";
}

Scene default_scene() {
    Scene s = load_scene_json_text(default_scene_json(), "", "<embedded>");
    s.source = "<embedded>";
    return s;
}

}  // namespace stochz
