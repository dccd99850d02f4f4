// Scene JSON loader.
//
// ---------------------------------------------------------------------------
// Scene JSON schema (stochz)
// ---------------------------------------------------------------------------
// Top level object; every key is optional unless marked (required):
//   "name":        string                 default: file stem ("default" if none)
//   "description": string                 free text, ignored
//   "width":       integer in [1, 16384]  default 640
//   "height":      integer in [1, 16384]  default 360
//   "camera":      camera object          default: auto-frame (see below)
//   "objects":     array of objects (required; may be empty only with a camera)
//
// camera, explicit form:
//   "position": [x, y, z]   (required) eye
//   "target":   [x, y, z]   (required) point looked at (!= position)
//   "up":       [x, y, z]   default [0, 1, 0]; not parallel to target-position
//   "yfov_deg": number in (0, 180), default 45
//   "znear":    number > 0, default 0.1
//   "zfar":     number, 0 or > znear; default 0 (0 = infinite far plane)
// camera, from a glTF object:
//   "gltf":   integer >= 0  index into that glTF file's cameras[]; the first
//             node using it in scene traversal gives the pose (object
//             transform applied). aspectRatio of the camera if given, else
//             width/height. Orthographic cameras: error (not supported).
//   "object": integer       index into "objects" of a gltf object; default:
//             the first gltf object
// camera absent: look at the centre of the world bounds of all geometry from
//   direction (1, 0.8, 1.6), yfov 45 deg, at the distance where the bounding
//   sphere fits (+5%); znear = max(dist - 1.5 r, 0.001 dist), zfar = dist + 1.5 r.
//
// objects[i]: exactly one of "type" (procedural) or "gltf" (file), plus
//   "name":      string (default "objects[i]:<type>" / file stem)
//   "transform": transform object (default identity)
//   "state":     state object
// glTF object:
//   "gltf": string, path of a .gltf/.glb (relative to the scene JSON's
//           directory, or absolute). Draw order: glTF scene traversal order.
// procedural objects ("type" and its parameters; defaults in brackets):
//   "plane" | "grid": XZ plane at y = 0 facing +y, centred.
//       "size": number or [sx, sz] (> 0) [10]; "subdivisions": int or [nx, nz] [1]
//       -> 2*nx*nz triangles
//   "box": centred box. "size": number or [sx, sy, sz] (> 0) [1] -> 12 triangles
//   "sphere": UV sphere. "radius" (> 0) [1], "segments" (>= 3) [32],
//       "rings" (>= 2) [16] -> 2*segments*(rings-1) triangles
//   "terrain": heightfield, sum of seeded sines, centred, facing +y.
//       "size": number or [sx, sz] [100]; "resolution": int or [nx, nz] quads
//       [64]; "amplitude" (>= 0) [5]; "seed" (0..4294967295) [1];
//       "octaves" (1..16) [4] -> 2*nx*nz triangles
//   "sphere_field": "count" (1..100000) [16] spheres, one draw each, centres
//       uniform in "region": {"min": [x,y,z], "max": [x,y,z]}
//       [{-10,0,-10},{10,2,10}], radius uniform in "radius": number or
//       [min, max] [[0.5, 1]], "seed" [1], "segments" [16], "rings" [8]
//   Limits: grid axes <= 4096 subdivisions, <= 4M quads; sphere segments and
//   rings <= 4096, <= 4M triangles; whole scene <= 64M triangles.
// transform (model = T * R * S):
//   "translate": [x, y, z]
//   "rotate_deg": [rx, ry, rz]  degrees; R = Rz * Ry * Rx (X applied first)
//   "rotate_axis_angle": [ax, ay, az, deg]  (exclusive with rotate_deg)
//   "scale": number or [sx, sy, sz], non-zero
//   "matrix": 16 numbers, column-major (exclusive with all of the above)
// state:
//   "compare": "never"|"less"|"equal"|"less_equal"|"greater"|"not_equal"|
//              "greater_equal"|"always"  [less]
//   "cull": "back"|"none"|"front"  [back; for glTF objects without "cull":
//           none for doubleSided materials, back otherwise]
//   "depth_write": boolean [true]
//
// Unknown keys at any level, wrong JSON types, out-of-range values and
// duplicate keys are InputErrors naming the key path, e.g.
//   "scene.json: objects[2].trnasform: unknown key".
// ---------------------------------------------------------------------------
#include <cmath>
#include <initializer_list>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "gltf_loader.h"
#include "procedural.h"
#include "scene.h"

namespace stochz {

using nlohmann::json;
using namespace loader_detail;

namespace {

const double kPi = 3.14159265358979323846;

class Reader {
public:
    explicit Reader(const std::string& file) : file_(file) {}
    const std::string& file() const { return file_; }

    [[noreturn]] void fail(const std::string& field, const std::string& what) const {
        throw input_error(file_, field, what);
    }

    static std::string at(const std::string& p, const std::string& k) { return p.empty() ? k : p + "." + k; }

    static const char* type_name(const json& j) {
        switch (j.type()) {
            case json::value_t::null: return "null";
            case json::value_t::object: return "an object";
            case json::value_t::array: return "an array";
            case json::value_t::string: return "a string";
            case json::value_t::boolean: return "a boolean";
            case json::value_t::number_integer:
            case json::value_t::number_unsigned: return "an integer";
            case json::value_t::number_float: return "a number";
            default: return "an unsupported JSON value";
        }
    }

    void object(const json& j, const std::string& p) const {
        if (!j.is_object()) fail(p.empty() ? "<root>" : p, std::string("must be an object, got ") + type_name(j));
    }

    void keys(const json& o, const std::string& p, std::initializer_list<const char*> allowed) const {
        for (auto it = o.begin(); it != o.end(); ++it) {
            bool ok = false;
            for (const char* a : allowed)
                if (it.key() == a) ok = true;
            if (!ok) fail(at(p, it.key()), "unknown key");
        }
    }

    const json* find(const json& o, const char* k) const {
        auto it = o.find(k);
        return it == o.end() ? nullptr : &*it;
    }

    double number(const json& j, const std::string& p) const {
        if (!j.is_number()) fail(p, std::string("must be a number, got ") + type_name(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) fail(p, "must be finite");
        return v;
    }

    double num(const json& o, const std::string& p, const char* k, double def, double lo, bool lo_excl, double hi,
               bool hi_excl) const {
        const json* j = find(o, k);
        if (!j) return def;
        const std::string q = at(p, k);
        const double v = number(*j, q);
        if ((lo_excl ? v <= lo : v < lo) || (hi_excl ? v >= hi : v > hi))
            fail(q, "value " + j->dump() + " out of range " + (lo_excl ? "(" : "[") + fmt(lo) + ", " + fmt(hi) +
                        (hi_excl ? ")" : "]"));
        return v;
    }

    int64_t integer(const json& j, const std::string& p, int64_t lo, int64_t hi) const {
        if (!j.is_number_integer()) fail(p, std::string("must be an integer, got ") + type_name(j));
        if (j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(hi))
            fail(p, "value " + j.dump() + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        const int64_t v = j.get<int64_t>();
        if (v < lo || v > hi)
            fail(p, "value " + j.dump() + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return v;
    }

    int64_t integer(const json& o, const std::string& p, const char* k, int64_t def, int64_t lo, int64_t hi) const {
        const json* j = find(o, k);
        return j ? integer(*j, at(p, k), lo, hi) : def;
    }

    bool boolean(const json& o, const std::string& p, const char* k, bool def) const {
        const json* j = find(o, k);
        if (!j) return def;
        if (!j->is_boolean()) fail(at(p, k), std::string("must be a boolean, got ") + type_name(*j));
        return j->get<bool>();
    }

    std::string string(const json& j, const std::string& p) const {
        if (!j.is_string()) fail(p, std::string("must be a string, got ") + type_name(j));
        return j.get<std::string>();
    }

    std::vector<double> numbers(const json& j, const std::string& p, size_t n) const {
        if (!j.is_array()) fail(p, std::string("must be an array of ") + std::to_string(n) + " numbers, got " + type_name(j));
        if (j.size() != n)
            fail(p, "must have " + std::to_string(n) + " elements, got " + std::to_string(j.size()));
        std::vector<double> v(n);
        for (size_t i = 0; i < n; ++i) v[i] = number(j[i], p + "[" + std::to_string(i) + "]");
        return v;
    }

    glm::dvec3 vec3(const json& j, const std::string& p) const {
        const auto v = numbers(j, p, 3);
        return glm::dvec3(v[0], v[1], v[2]);
    }

    // number or array of n numbers, each > 0
    std::vector<double> sizes(const json& o, const std::string& p, const char* k, size_t n, double def) const {
        const json* j = find(o, k);
        std::vector<double> v(n, def);
        if (!j) return v;
        const std::string q = at(p, k);
        if (j->is_number()) {
            v.assign(n, number(*j, q));
        } else if (j->is_array()) {
            v = numbers(*j, q, n);
        } else {
            fail(q, "must be a number or an array of " + std::to_string(n) + " numbers, got " + type_name(*j));
        }
        for (size_t i = 0; i < n; ++i)
            if (!(v[i] > 0.0)) fail(q, "must be > 0");
        return v;
    }

    // int or [n0, n1], each in [lo, hi]
    std::pair<int, int> int_pair(const json& o, const std::string& p, const char* k, int def, int lo, int hi) const {
        const json* j = find(o, k);
        if (!j) return {def, def};
        const std::string q = at(p, k);
        if (j->is_array()) {
            if (j->size() != 2) fail(q, "must have 2 elements, got " + std::to_string(j->size()));
            return {int(integer((*j)[0], q + "[0]", lo, hi)), int(integer((*j)[1], q + "[1]", lo, hi))};
        }
        if (!j->is_number_integer())
            fail(q, std::string("must be an integer or an array of 2 integers, got ") + type_name(*j));
        const int v = int(integer(*j, q, lo, hi));
        return {v, v};
    }

    static std::string fmt(double v) {
        if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
        json j = v;
        return j.dump();
    }

private:
    std::string file_;
};

glm::dmat4 read_transform(const Reader& r, const json& o, const std::string& p) {
    r.object(o, p);
    r.keys(o, p, {"translate", "rotate_deg", "rotate_axis_angle", "scale", "matrix"});
    if (const json* m = r.find(o, "matrix")) {
        for (const char* k : {"translate", "rotate_deg", "rotate_axis_angle", "scale"})
            if (o.contains(k)) r.fail(Reader::at(p, k), "not allowed together with matrix");
        const auto v = r.numbers(*m, Reader::at(p, "matrix"), 16);
        const glm::dmat4 M = glm::make_mat4(v.data());
        const double det = glm::determinant(M);
        if (!(std::fabs(det) > 0.0) || !std::isfinite(det)) r.fail(Reader::at(p, "matrix"), "matrix is singular");
        return M;
    }
    glm::dmat4 T(1.0), R(1.0), S(1.0);
    if (const json* t = r.find(o, "translate")) T = glm::translate(glm::dmat4(1.0), r.vec3(*t, Reader::at(p, "translate")));
    const json* rd = r.find(o, "rotate_deg");
    const json* ra = r.find(o, "rotate_axis_angle");
    if (rd && ra) r.fail(Reader::at(p, "rotate_axis_angle"), "not allowed together with rotate_deg");
    if (rd) {
        const glm::dvec3 a = r.vec3(*rd, Reader::at(p, "rotate_deg")) * (kPi / 180.0);
        const glm::dmat4 I(1.0);
        R = glm::rotate(I, a.z, glm::dvec3(0, 0, 1)) * glm::rotate(I, a.y, glm::dvec3(0, 1, 0)) *
            glm::rotate(I, a.x, glm::dvec3(1, 0, 0));
    }
    if (ra) {
        const auto v = r.numbers(*ra, Reader::at(p, "rotate_axis_angle"), 4);
        const glm::dvec3 axis(v[0], v[1], v[2]);
        if (!(glm::length(axis) > 0.0)) r.fail(Reader::at(p, "rotate_axis_angle"), "axis must be non-zero");
        R = glm::rotate(glm::dmat4(1.0), v[3] * (kPi / 180.0), glm::normalize(axis));
    }
    if (const json* s = r.find(o, "scale")) {
        const std::string q = Reader::at(p, "scale");
        glm::dvec3 sc;
        if (s->is_number())
            sc = glm::dvec3(r.number(*s, q));
        else if (s->is_array())
            sc = r.vec3(*s, q);
        else
            r.fail(q, std::string("must be a number or an array of 3 numbers, got ") + Reader::type_name(*s));
        if (sc.x == 0.0 || sc.y == 0.0 || sc.z == 0.0) r.fail(q, "must be non-zero");
        S = glm::scale(glm::dmat4(1.0), sc);
    }
    return T * R * S;
}

// Returns the state; *cull_set tells whether "cull" was given.
RenderState read_state(const Reader& r, const json& o, const std::string& p, bool* cull_set) {
    r.object(o, p);
    r.keys(o, p, {"compare", "cull", "depth_write"});
    RenderState s;
    *cull_set = false;
    if (const json* c = r.find(o, "compare")) {
        const std::string q = Reader::at(p, "compare");
        const std::string v = r.string(*c, q);
        if (!parse_compare(v, s.compare))
            r.fail(q, "unknown compare function \"" + v +
                          "\" (expected never, less, equal, less_equal, greater, not_equal, greater_equal, always)");
    }
    if (const json* c = r.find(o, "cull")) {
        const std::string q = Reader::at(p, "cull");
        const std::string v = r.string(*c, q);
        if (!parse_cull(v, s.cull)) r.fail(q, "unknown cull mode \"" + v + "\" (expected none, back, front)");
        *cull_set = true;
    }
    s.depth_write = r.boolean(o, p, "depth_write", true);
    return s;
}

void add_draw(Scene& s, std::shared_ptr<const Mesh> mesh, const glm::dmat4& model, const RenderState& st,
              const std::string& name) {
    Draw d;
    d.mesh = std::move(mesh);
    d.model = model;
    d.state = st;
    d.name = name;
    s.draws.push_back(std::move(d));
}

void procedural_object(const Reader& r, const json& o, const std::string& p, const std::string& type,
                       const glm::dmat4& M, const RenderState& st, const std::string& name, Scene& scene) {
    namespace pg = procedural;
    const std::initializer_list<const char*> common = {"type", "name", "transform", "state"};
    auto keys = [&](std::initializer_list<const char*> extra) {
        for (auto it = o.begin(); it != o.end(); ++it) {
            bool ok = false;
            for (const char* a : common) ok = ok || it.key() == a;
            for (const char* a : extra) ok = ok || it.key() == a;
            if (!ok) r.fail(Reader::at(p, it.key()), "unknown key for type \"" + type + "\"");
        }
    };
    auto check_quads = [&](const char* k, std::pair<int, int> n) {
        if (uint64_t(n.first) * uint64_t(n.second) > pg::kMaxGridQuads)
            r.fail(Reader::at(p, k), "more than " + std::to_string(pg::kMaxGridQuads) + " quads");
    };
    auto check_sphere = [&](int seg, int rings) {
        if (2ull * uint64_t(seg) * uint64_t(rings - 1) > pg::kMaxSphereTriangles)
            r.fail(Reader::at(p, "segments"), "sphere exceeds " + std::to_string(pg::kMaxSphereTriangles) + " triangles");
    };
    if (type == "plane" || type == "grid") {
        keys({"size", "subdivisions"});
        const auto sz = r.sizes(o, p, "size", 2, 10.0);
        const auto n = r.int_pair(o, p, "subdivisions", 1, 1, pg::kMaxGridSubdiv);
        check_quads("subdivisions", n);
        add_draw(scene, pg::make_plane(sz[0], sz[1], n.first, n.second), M, st, name);
    } else if (type == "box") {
        keys({"size"});
        const auto sz = r.sizes(o, p, "size", 3, 1.0);
        add_draw(scene, pg::make_box(glm::dvec3(sz[0], sz[1], sz[2])), M, st, name);
    } else if (type == "sphere") {
        keys({"radius", "segments", "rings"});
        const double rad = r.num(o, p, "radius", 1.0, 0.0, true, HUGE_VAL, false);
        const int seg = int(r.integer(o, p, "segments", 32, 3, pg::kMaxSphereSegments));
        const int rings = int(r.integer(o, p, "rings", 16, 2, pg::kMaxSphereRings));
        check_sphere(seg, rings);
        add_draw(scene, pg::make_sphere(rad, seg, rings), M, st, name);
    } else if (type == "terrain") {
        keys({"size", "resolution", "amplitude", "seed", "octaves"});
        pg::TerrainParams tp;
        const auto sz = r.sizes(o, p, "size", 2, 100.0);
        tp.size_x = sz[0];
        tp.size_z = sz[1];
        const auto n = r.int_pair(o, p, "resolution", 64, 1, pg::kMaxGridSubdiv);
        check_quads("resolution", n);
        tp.nx = n.first;
        tp.nz = n.second;
        tp.amplitude = r.num(o, p, "amplitude", 5.0, 0.0, false, HUGE_VAL, false);
        tp.seed = uint32_t(r.integer(o, p, "seed", 1, 0, 4294967295ll));
        tp.octaves = int(r.integer(o, p, "octaves", 4, 1, pg::kMaxTerrainOctaves));
        add_draw(scene, pg::make_terrain(tp), M, st, name);
    } else if (type == "sphere_field") {
        keys({"count", "seed", "region", "radius", "segments", "rings"});
        pg::SphereFieldParams sp;
        sp.count = int(r.integer(o, p, "count", 16, 1, pg::kMaxSphereFieldCount));
        sp.seed = uint32_t(r.integer(o, p, "seed", 1, 0, 4294967295ll));
        if (const json* reg = r.find(o, "region")) {
            const std::string q = Reader::at(p, "region");
            r.object(*reg, q);
            r.keys(*reg, q, {"min", "max"});
            if (!reg->contains("min")) r.fail(Reader::at(q, "min"), "required key missing");
            if (!reg->contains("max")) r.fail(Reader::at(q, "max"), "required key missing");
            sp.region_min = r.vec3((*reg)["min"], Reader::at(q, "min"));
            sp.region_max = r.vec3((*reg)["max"], Reader::at(q, "max"));
            for (int a = 0; a < 3; ++a)
                if (sp.region_min[a] > sp.region_max[a]) r.fail(q, "min must be <= max");
        }
        if (const json* rad = r.find(o, "radius")) {
            const std::string q = Reader::at(p, "radius");
            if (rad->is_number()) {
                sp.radius_min = sp.radius_max = r.number(*rad, q);
            } else if (rad->is_array()) {
                const auto v = r.numbers(*rad, q, 2);
                sp.radius_min = v[0];
                sp.radius_max = v[1];
            } else {
                r.fail(q, std::string("must be a number or [min, max], got ") + Reader::type_name(*rad));
            }
            if (!(sp.radius_min > 0.0) || sp.radius_min > sp.radius_max) r.fail(q, "need 0 < min <= max");
        }
        sp.segments = int(r.integer(o, p, "segments", 16, 3, pg::kMaxSphereSegments));
        sp.rings = int(r.integer(o, p, "rings", 8, 2, pg::kMaxSphereRings));
        check_sphere(sp.segments, sp.rings);
        auto draws = pg::make_sphere_field(sp, st, name);
        for (auto& d : draws) {
            d.model = M * d.model;
            scene.draws.push_back(std::move(d));
        }
    } else {
        r.fail(Reader::at(p, "type"),
               "unknown object type \"" + type + "\" (expected plane, grid, box, sphere, terrain, sphere_field)");
    }
}

}  // namespace

Scene load_scene_json_text(const std::string& text, const std::string& base_dir, const std::string& file) {
    const Reader r(file);
    const json root = parse_json_strict(text, file);
    r.object(root, "");
    r.keys(root, "", {"name", "description", "width", "height", "camera", "objects"});

    Scene scene;
    scene.source = file;
    scene.name = file.empty() || file == "<embedded>" ? "default" : file_stem(file);
    if (const json* n = r.find(root, "name")) scene.name = r.string(*n, "name");
    if (const json* d = r.find(root, "description")) r.string(*d, "description");
    scene.width = int(r.integer(root, "", "width", 640, 1, 16384));
    scene.height = int(r.integer(root, "", "height", 360, 1, 16384));
    const double aspect = double(scene.width) / double(scene.height);

    // ---- camera (parsed before objects so its errors come first) ------------
    const json* cam = r.find(root, "camera");
    bool cam_explicit = false, cam_gltf = false;
    int cam_gltf_index = -1, cam_gltf_object = -1;
    Camera explicit_cam;
    if (cam) {
        r.object(*cam, "camera");
        if (cam->contains("gltf")) {
            r.keys(*cam, "camera", {"gltf", "object"});
            cam_gltf = true;
            cam_gltf_index = int(r.integer((*cam)["gltf"], "camera.gltf", 0, std::numeric_limits<int32_t>::max()));
            cam_gltf_object = int(r.integer(*cam, "camera", "object", -1, 0, std::numeric_limits<int32_t>::max()));
        } else {
            r.keys(*cam, "camera", {"position", "target", "up", "yfov_deg", "znear", "zfar"});
            if (!cam->contains("position")) r.fail("camera.position", "required key missing");
            if (!cam->contains("target")) r.fail("camera.target", "required key missing");
            const glm::dvec3 eye = r.vec3((*cam)["position"], "camera.position");
            const glm::dvec3 target = r.vec3((*cam)["target"], "camera.target");
            glm::dvec3 up(0.0, 1.0, 0.0);
            if (const json* u = r.find(*cam, "up")) up = r.vec3(*u, "camera.up");
            const double yfov = r.num(*cam, "camera", "yfov_deg", 45.0, 0.0, true, 180.0, true) * (kPi / 180.0);
            const double zn = r.num(*cam, "camera", "znear", 0.1, 0.0, true, HUGE_VAL, false);
            const double zf = r.num(*cam, "camera", "zfar", 0.0, 0.0, false, HUGE_VAL, false);
            if (zf != 0.0 && !(zf > zn)) r.fail("camera.zfar", "must be 0 (infinite) or > znear");
            const glm::dvec3 dir = target - eye;
            if (!(glm::length(dir) > 0.0)) r.fail("camera.target", "must differ from camera.position");
            if (!(glm::length(up) > 0.0)) r.fail("camera.up", "must be non-zero");
            if (!(glm::length(glm::cross(glm::normalize(dir), glm::normalize(up))) > 1e-9))
                r.fail("camera.up", "parallel to the view direction");
            explicit_cam.view = make_look_at(eye, target, up);
            explicit_cam.proj = make_perspective_d3d(yfov, aspect, zn, zf);
            explicit_cam.znear = zn;
            explicit_cam.zfar = zf;
            explicit_cam.yfov_rad = yfov;
            cam_explicit = true;
        }
    }

    // ---- objects -------------------------------------------------------------
    const json* objs = r.find(root, "objects");
    if (!objs) r.fail("objects", "required key missing");
    if (!objs->is_array()) r.fail("objects", std::string("must be an array, got ") + Reader::type_name(*objs));
    if (objs->size() > 100000) r.fail("objects", "more than 100000 objects");
    int first_gltf = -1;
    std::vector<GltfResult> gltf_results(objs->size());
    std::vector<std::string> gltf_paths(objs->size());
    for (size_t i = 0; i < objs->size(); ++i) {
        const json& o = (*objs)[i];
        const std::string p = "objects[" + std::to_string(i) + "]";
        r.object(o, p);
        const json* ty = r.find(o, "type");
        const json* gl = r.find(o, "gltf");
        if (ty && gl) r.fail(p + ".gltf", "an object has either \"type\" or \"gltf\", not both");
        if (!ty && !gl) r.fail(p, "needs \"type\" (procedural) or \"gltf\" (file)");
        glm::dmat4 M(1.0);
        if (const json* t = r.find(o, "transform")) M = read_transform(r, *t, p + ".transform");
        RenderState st;
        bool cull_set = false;
        if (const json* s = r.find(o, "state")) st = read_state(r, *s, p + ".state", &cull_set);
        std::string name;
        if (const json* n = r.find(o, "name")) name = r.string(*n, p + ".name");
        if (gl) {
            r.keys(o, p, {"gltf", "name", "transform", "state"});
            const std::string rel = r.string(*gl, p + ".gltf");
            if (rel.empty()) r.fail(p + ".gltf", "empty path");
            const std::string path = join_path(base_dir, rel);
            GltfOptions go;
            go.root = M;
            go.state = st;
            go.cull_override = cull_set;
            go.name_prefix = name.empty() ? file_stem(path) : name;
            try {
                gltf_results[i] = append_gltf(path, go, scene);
            } catch (const InputError& e) {
                throw input_error(file, p + ".gltf", e.what());
            }
            gltf_paths[i] = path;
            if (first_gltf < 0) first_gltf = int(i);
        } else {
            const std::string type = r.string(*ty, p + ".type");
            procedural_object(r, o, p, type, M, st, name.empty() ? p + ":" + type : name, scene);
        }
        if (scene.triangle_count() > kMaxSceneTriangles)
            r.fail(p, "scene exceeds " + std::to_string(kMaxSceneTriangles) + " triangles");
    }

    // ---- camera --------------------------------------------------------------
    if (cam_explicit) {
        scene.camera = explicit_cam;
    } else if (cam_gltf) {
        int oi = cam_gltf_object;
        if (oi < 0) {
            oi = first_gltf;
            if (oi < 0) r.fail("camera.gltf", "no gltf object in objects");
        } else if (size_t(oi) >= objs->size() || gltf_paths[size_t(oi)].empty()) {
            r.fail("camera.object", "objects[" + std::to_string(oi) + "] is not a gltf object");
        }
        const GltfResult& g = gltf_results[size_t(oi)];
        if (size_t(cam_gltf_index) >= g.camera_count)
            r.fail("camera.gltf", "camera " + std::to_string(cam_gltf_index) + " out of range (" +
                                      gltf_paths[size_t(oi)] + " has " + std::to_string(g.camera_count) + " cameras)");
        const GltfCameraNode* cn = nullptr;
        for (const auto& c : g.cameras)
            if (c.camera == cam_gltf_index) {
                cn = &c;
                break;
            }
        if (!cn)
            r.fail("camera.gltf", "no node in the scene of " + gltf_paths[size_t(oi)] + " uses cameras[" +
                                      std::to_string(cam_gltf_index) + "]");
        try {
            scene.camera = make_gltf_camera(*cn, aspect, gltf_paths[size_t(oi)]);
        } catch (const InputError& e) {
            throw input_error(file, "camera.gltf", e.what());
        }
    } else {
        scene.camera = auto_frame_camera(scene, aspect, file);
    }
    return scene;
}

}  // namespace stochz
