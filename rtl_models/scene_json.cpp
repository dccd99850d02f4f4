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
//   "shutter":     {"open": s, "close": s} animation times (seconds, finite)
//                  the shutter spans; close >= open; default open 0, close =
//                  open. They select glTF animation times only: procedural
//                  motion below is given directly as the state at close.
//   "camera":      camera object          default: auto-frame (see below)
//   "objects":     array of objects (required; may be empty only with a camera)
//
// Motion over the shutter: every object and the camera has a state at
// shutter open (the usual keys) and at shutter close ("motion", "close",
// glTF animation); the pipeline moves vertices linearly in clip space in
// between. Anything not given at close equals its open state.
//
// camera, explicit form:
//   "position": [x, y, z]   (required) eye
//   "target":   [x, y, z]   (required) point looked at (!= position)
//   "up":       [x, y, z]   default [0, 1, 0]; not parallel to target-position
//   "yfov_deg": number in (0, 180), default 45
//   "znear":    number > 0, default 0.1
//   "zfar":     number, 0 or > znear; default 0 (0 = infinite far plane)
//   "close":    {"position", "target", "up"} pose at shutter close; each key
//               defaults to the open one (moving camera)
//   "lens":     lens object (default: pinhole)
// camera, from a glTF object:
//   "gltf":   integer >= 0  index into that glTF file's cameras[]; the first
//             node using it in scene traversal gives the pose (object
//             transform applied; its animation, if any, gives the pose at
//             close). aspectRatio of the camera if given, else
//             width/height. Orthographic cameras: error (not supported).
//   "object": integer       index into "objects" of a gltf object; default:
//             the first gltf object
//   "lens":   lens object (default: pinhole)
// camera absent: look at the centre of the world bounds of all geometry
//   (over the shutter) from direction (1, 0.8, 1.6), yfov 45 deg, at the
//   distance where the bounding sphere fits (+5%);
//   znear = max(dist - 1.5 r, 0.001 dist), zfar = dist + 1.5 r.
// lens (thin lens, thesis Eq. 10-12; fixed over the shutter):
//   "aperture_radius": number >= 0, world units           [0 = pinhole]
//   or "f_number": N > 0 with "focal_length": f > 0 (world units):
//       aperture_radius = f / (2 N)
//   "focus_distance": number > 0, view-space distance of the plane in focus
//   or "focus_point": [x, y, z], focus_distance = its view depth at open
//   (one of the two is required when the aperture is > 0)
//   "aspect": number > 0, lens aspect xi (vertical / horizontal radius) [1]
//
// objects[i]: exactly one of "type" (procedural) or "gltf" (file), plus
//   "name":      string (default "objects[i]:<type>" / file stem)
//   "transform": transform object (default identity): model at shutter open
//   "state":     state object
//   "motion":    motion object (below; default: static)
// glTF object:
//   "gltf": string, path of a .gltf/.glb (relative to the scene JSON's
//           directory, or absolute). Draw order: glTF scene traversal order.
//   "animation": integer index into the file's animations[], a name, true
//           (all animations, the default) or false (none: the file's static
//           pose). Channels are evaluated at shutter.open and shutter.close
//           (times clamp to each sampler's keyframe range); with all
//           animations, later ones override earlier ones on the same target.
//           Skins and morph targets are always applied (see gltf_loader.h).
//   "motion": {"transform_close": transform} extra root transform at close
//           (rigid motion of the whole file; default: "transform")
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
//   "lathe": surface of revolution about +y. "profile" (required): 3..4096
//       [r, y] points from a point on the axis (r = 0) at the bottom, through
//       points with r > 0, to a point on the axis at the top, going
//       counter-clockwise around the cross-section (outward faces);
//       "segments" (3..4096) [32] -> 2*segments*(points-2) triangles
//   "chess_piece": Staunton-like lathe standing on y = 0. "piece" (required):
//       "pawn"|"rook"|"bishop"|"queen"|"king"; "height" (> 0) [1];
//       "segments" (3..4096) [32]; "detail" (1..256) [8] points per arc
//   "skinned_tube": dense capped tube along +y from the origin, linear-blend
//       skinned to a chain of equal bones (the papers' hard case: per-vertex
//       motion). "length" [4], "radius" [0.4] (> 0), "taper" [0, 1) [0.3]
//       (tip radius = radius * (1 - taper)), "segments" (3..4096) [64],
//       "rings" (1..4096) [64], "bones" (1..8) [3], "blend" (0, 1] [0.5]
//       (fraction of a bone over which neighbours blend, smoothstep
//       weights), "bend_axis" [0, 0, 1] (joints turn about it), "pose":
//       degrees per joint, one per bone, [all 0] (joint b sits at
//       y = b * length / bones; children follow parents)
//       -> 2*segments*(rings+1) triangles (256 x 191: 98,304)
//   Limits: grid axes <= 4096 subdivisions, <= 4M quads; sphere segments and
//   rings <= 4096, <= 4M triangles (lathes and tubes likewise); whole scene
//   <= 64M triangles.
// motion (state at shutter close; keys allowed depend on the type):
//   "transform_close": transform; model at close [= "transform"] (all types;
//       for sphere_field it moves the whole field)
//   "deform": per-vertex motion of one mesh (every type but sphere_field):
//       {"type": "twist"|"bend" (required), "angle_deg" (required; total
//        angle at close over the mesh's extent along the axis; twist in
//        [-3600, 3600], bend in [-360, 360]), "axis": "x"|"y"|"z" [y] (twist
//        axis / bend spine: the line through the object-space origin),
//        "toward": "x"|"y"|"z" (bend only, != axis) [x, or y if axis is x]}.
//       The open mesh is undeformed; parameter s = (p.axis - lo) / (hi - lo)
//       over the mesh's bounds: twist rotates by angle * s about the axis
//       (right-handed); bend turns the spine into an arc of the same length
//       turning by angle towards +toward. Applied after "pose_close".
//   "pose_close": skinned_tube joint angles at close (degrees, one per bone)
//   sphere_field only: "speed": number or [min, max] (>= 0; required with
//       the keys below) world units each moving sphere travels over the
//       shutter, uniform in the range; "static_fraction" [0, 1] [0] chance
//       that a sphere stays still; "planar" boolean [false]: directions
//       uniform on the XZ circle instead of the unit sphere; "seed" [1].
//       Positions at open do not depend on these keys.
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
//   fragment shader (thesis §3.2.4, Fig. 13; any of the next three moves the
//   depth test after the shader, see rtl_models/shader_core.h):
//   "depth_output": boolean, or {"offset": [-1, 1] [0], "jitter": [0, 1] [0]}
//           the shader writes depth: d' = clamp(d + offset + jitter (2h - 1),
//           0, 1), h a per-sample hash in [0, 1)  [false]
//   "side_effects": boolean  the shader writes UAVs: it runs for every covered
//           sample, no coarse cull [false]
//   "discard_rate": number in [0, 1]: fraction of samples discarded, by a
//           hash of (draw, pixel, sample) [0]
//   "alpha_texture": path, or {"file" (required), "pixels_per_texel" (> 0)
//           [1], "offset": [x, y] pixels [per-draw hash]}: alpha test
//           (alpha < 0.5 discards) of an 8-bit grey / grey+alpha / RGBA image
//           (relative to the scene file), mapped onto the screen, repeating
//   "shading_cycles": integer in [1, 4096]: shader lane cycles a sample [1]
//
// Unknown keys at any level, wrong JSON types, out-of-range values and
// duplicate keys are InputErrors naming the key path, e.g.
//   "scene.json: objects[2].trnasform: unknown key".
// ---------------------------------------------------------------------------
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <stb_image.h>

#include "rtl_models/json_util.h"

#include "errors.h"
#include "gltf_loader.h"
#include "procedural.h"
#include "sample_pattern.h"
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


    void object(const json& j, const std::string& p) const {
        if (!j.is_object()) fail(p.empty() ? "<root>" : p, std::string("must be an object, got ") + json_type_name(j));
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
        if (!j.is_number()) fail(p, std::string("must be a number, got ") + json_type_name(j));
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
        if (!j.is_number_integer()) fail(p, std::string("must be an integer, got ") + json_type_name(j));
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
        if (!j->is_boolean()) fail(at(p, k), std::string("must be a boolean, got ") + json_type_name(*j));
        return j->get<bool>();
    }

    std::string string(const json& j, const std::string& p) const {
        if (!j.is_string()) fail(p, std::string("must be a string, got ") + json_type_name(j));
        return j.get<std::string>();
    }

    std::vector<double> numbers(const json& j, const std::string& p, size_t n) const {
        if (!j.is_array()) fail(p, std::string("must be an array of ") + std::to_string(n) + " numbers, got " + json_type_name(j));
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
            fail(q, "must be a number or an array of " + std::to_string(n) + " numbers, got " + json_type_name(*j));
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
            fail(q, std::string("must be an integer or an array of 2 integers, got ") + json_type_name(*j));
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
            r.fail(q, std::string("must be a number or an array of 3 numbers, got ") + json_type_name(*s));
        if (sc.x == 0.0 || sc.y == 0.0 || sc.z == 0.0) r.fail(q, "must be non-zero");
        S = glm::scale(glm::dmat4(1.0), sc);
    }
    return T * R * S;
}

// Returns the state; *cull_set tells whether "cull" was given.
RenderState read_state(const Reader& r, const json& o, const std::string& p, bool* cull_set) {
    r.object(o, p);
    r.keys(o, p, {"compare", "cull", "depth_write", "depth_output", "side_effects", "discard_rate", "alpha_texture",
                  "shading_cycles"});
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

// An alpha mask image: 8-bit grey (the grey value is alpha), grey + alpha or
// RGBA (the alpha channel); RGB has no alpha and is an error.
std::shared_ptr<const AlphaMask> load_alpha_mask(const Reader& r, const std::string& path, const std::string& q) {
    int w = 0, h = 0, c = 0;
    unsigned char* px = stbi_load(path.c_str(), &w, &h, &c, 0);
    if (!px) r.fail(q, path + ": cannot read image (" + std::string(stbi_failure_reason()) + ")");
    auto m = std::make_shared<AlphaMask>();
    m->width = w;
    m->height = h;
    m->source = path;
    if (c == 3 || w < 1 || h < 1 || w > 4096 || h > 4096) {
        stbi_image_free(px);
        r.fail(q, path + (c == 3 ? ": RGB image has no alpha channel (use grey, grey+alpha or RGBA)"
                                 : ": image must be 1..4096 texels on each side"));
    }
    m->alpha.resize(size_t(w) * size_t(h));
    for (size_t i = 0; i < m->alpha.size(); ++i) m->alpha[i] = px[i * size_t(c) + size_t(c == 1 ? 0 : c - 1)];
    stbi_image_free(px);
    return m;
}

// Fragment shader keys of a state object (thesis §3.2.4): depth_output,
// side_effects, discard_rate, alpha_texture, shading_cycles.
ShaderState read_shader(const Reader& r, const json& o, const std::string& p, const std::string& base_dir) {
    ShaderState s;
    if (const json* d = r.find(o, "depth_output")) {
        const std::string q = Reader::at(p, "depth_output");
        if (d->is_boolean()) {
            s.depth_output = d->get<bool>();
        } else if (d->is_object()) {
            r.keys(*d, q, {"offset", "jitter"});
            s.depth_output = true;
            s.depth_offset = r.num(*d, q, "offset", 0.0, -1.0, false, 1.0, false);
            s.depth_jitter = r.num(*d, q, "jitter", 0.0, 0.0, false, 1.0, false);
        } else {
            r.fail(q, std::string("must be a boolean or {\"offset\", \"jitter\"}, got ") + json_type_name(*d));
        }
    }
    s.side_effects = r.boolean(o, p, "side_effects", false);
    s.discard_rate = r.num(o, p, "discard_rate", 0.0, 0.0, false, 1.0, false);
    if (const json* a = r.find(o, "alpha_texture")) {
        const std::string q = Reader::at(p, "alpha_texture");
        std::string file;
        if (a->is_string()) {
            file = r.string(*a, q);
        } else {
            r.object(*a, q);
            r.keys(*a, q, {"file", "pixels_per_texel", "offset"});
            const json* f = r.find(*a, "file");
            if (!f) r.fail(Reader::at(q, "file"), "required key missing");
            file = r.string(*f, Reader::at(q, "file"));
            const double ppt = r.num(*a, q, "pixels_per_texel", 1.0, 0.0, true, 65536.0, false);
            s.alpha_step = std::max<int64_t>(1, std::llround(ppt * kSubpixelScale));
            if (const json* off = r.find(*a, "offset")) {
                const std::string qo = Reader::at(q, "offset");
                const auto v = r.numbers(*off, qo, 2);
                for (double x : v)
                    if (!(std::fabs(x) <= 1e9)) r.fail(qo, "must be finite, |x| <= 1e9 pixels");
                s.alpha_offset_set = true;
                s.alpha_offset_x = std::llround(v[0] * kSubpixelScale);
                s.alpha_offset_y = std::llround(v[1] * kSubpixelScale);
            }
        }
        const std::string fq = a->is_string() ? q : Reader::at(q, "file");
        if (file.empty()) r.fail(fq, "empty path");
        s.alpha = load_alpha_mask(r, join_path(base_dir, file), fq);
    }
    s.shading_cycles = uint32_t(r.integer(o, p, "shading_cycles", 1, 1, 4096));
    return s;
}

int read_axis(const Reader& r, const json& o, const std::string& p, const char* k, int def) {
    const json* j = r.find(o, k);
    if (!j) return def;
    const std::string q = Reader::at(p, k);
    const std::string v = r.string(*j, q);
    if (v == "x") return 0;
    if (v == "y") return 1;
    if (v == "z") return 2;
    r.fail(q, "unknown axis \"" + v + "\" (expected x, y, z)");
}

procedural::Deform read_deform(const Reader& r, const json& o, const std::string& p) {
    r.object(o, p);
    r.keys(o, p, {"type", "angle_deg", "axis", "toward"});
    procedural::Deform d;
    const json* t = r.find(o, "type");
    if (!t) r.fail(Reader::at(p, "type"), "required key missing");
    const std::string ty = r.string(*t, Reader::at(p, "type"));
    if (ty == "twist")
        d.type = procedural::DeformType::Twist;
    else if (ty == "bend")
        d.type = procedural::DeformType::Bend;
    else
        r.fail(Reader::at(p, "type"), "unknown deformer \"" + ty + "\" (expected twist, bend)");
    if (!o.contains("angle_deg")) r.fail(Reader::at(p, "angle_deg"), "required key missing");
    d.angle_rad = r.num(o, p, "angle_deg", 0.0, -3600.0, false, 3600.0, false) * (kPi / 180.0);
    d.axis = read_axis(r, o, p, "axis", 1);
    if (d.type == procedural::DeformType::Twist) {
        if (o.contains("toward")) r.fail(Reader::at(p, "toward"), "only for type \"bend\"");
        d.toward = (d.axis + 1) % 3;
    } else {
        if (d.angle_rad < -2.0 * kPi || d.angle_rad > 2.0 * kPi)
            r.fail(Reader::at(p, "angle_deg"), "bend angle must be in [-360, 360]");
        d.toward = read_axis(r, o, p, "toward", d.axis == 0 ? 1 : 0);
        if (d.toward == d.axis) r.fail(Reader::at(p, "toward"), "must differ from axis");
    }
    return d;
}

std::vector<double> read_pose(const Reader& r, const json& j, const std::string& p, int bones) {
    const std::vector<double> v = r.numbers(j, p, size_t(bones));
    for (size_t i = 0; i < v.size(); ++i)
        if (std::fabs(v[i]) > 3600.0) r.fail(p + "[" + std::to_string(i) + "]", "angle out of range [-3600, 3600]");
    return v;
}

void procedural_object(const Reader& r, const json& o, const std::string& p, const std::string& type,
                       const glm::dmat4& M, const RenderState& st, const std::string& name, Scene& scene) {
    namespace pg = procedural;
    const std::initializer_list<const char*> common = {"type", "name", "transform", "state", "motion"};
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
    // ---- motion: keys allowed depend on the type ----------------------------
    const json* mo = r.find(o, "motion");
    const std::string mp = Reader::at(p, "motion");
    const bool single = type != "sphere_field";
    if (mo) {
        r.object(*mo, mp);
        for (auto it = mo->begin(); it != mo->end(); ++it) {
            const std::string& k = it.key();
            const bool ok = k == "transform_close" || (single && k == "deform") ||
                            (type == "skinned_tube" && k == "pose_close") ||
                            (type == "sphere_field" && (k == "speed" || k == "static_fraction" || k == "planar" ||
                                                        k == "seed"));
            if (!ok) r.fail(Reader::at(mp, k), "unknown key for type \"" + type + "\"");
        }
    }
    glm::dmat4 M_close = M;
    if (mo)
        if (const json* tc = r.find(*mo, "transform_close")) M_close = read_transform(r, *tc, Reader::at(mp, "transform_close"));

    // Draws with object-local model / model_close (identity for single meshes).
    std::vector<Draw> ds;
    auto one = [&](std::shared_ptr<const Mesh> m) {
        Draw d;
        d.mesh = std::move(m);
        d.state = st;
        d.name = name;
        ds.push_back(std::move(d));
    };
    if (type == "plane" || type == "grid") {
        keys({"size", "subdivisions"});
        const auto sz = r.sizes(o, p, "size", 2, 10.0);
        const auto n = r.int_pair(o, p, "subdivisions", 1, 1, pg::kMaxGridSubdiv);
        check_quads("subdivisions", n);
        one(pg::make_plane(sz[0], sz[1], n.first, n.second));
    } else if (type == "box") {
        keys({"size"});
        const auto sz = r.sizes(o, p, "size", 3, 1.0);
        one(pg::make_box(glm::dvec3(sz[0], sz[1], sz[2])));
    } else if (type == "sphere") {
        keys({"radius", "segments", "rings"});
        const double rad = r.num(o, p, "radius", 1.0, 0.0, true, HUGE_VAL, false);
        const int seg = int(r.integer(o, p, "segments", 32, 3, pg::kMaxSphereSegments));
        const int rings = int(r.integer(o, p, "rings", 16, 2, pg::kMaxSphereRings));
        check_sphere(seg, rings);
        one(pg::make_sphere(rad, seg, rings));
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
        one(pg::make_terrain(tp));
    } else if (type == "lathe") {
        keys({"profile", "segments"});
        const json* pr = r.find(o, "profile");
        const std::string q = Reader::at(p, "profile");
        if (!pr) r.fail(q, "required key missing");
        if (!pr->is_array()) r.fail(q, std::string("must be an array of [r, y] pairs, got ") + json_type_name(*pr));
        if (pr->size() > pg::kMaxLatheProfile)
            r.fail(q, "more than " + std::to_string(pg::kMaxLatheProfile) + " points");
        std::vector<glm::dvec2> prof;
        for (size_t i = 0; i < pr->size(); ++i) {
            const auto v = r.numbers((*pr)[i], q + "[" + std::to_string(i) + "]", 2);
            prof.emplace_back(v[0], v[1]);
        }
        const std::string problem = pg::check_lathe_profile(prof);
        if (!problem.empty()) r.fail(q, problem);
        const int seg = int(r.integer(o, p, "segments", 32, 3, pg::kMaxLatheSegments));
        if (2ull * uint64_t(seg) * uint64_t(prof.size() - 2) > pg::kMaxSphereTriangles)
            r.fail(Reader::at(p, "segments"), "lathe exceeds " + std::to_string(pg::kMaxSphereTriangles) + " triangles");
        one(pg::make_lathe(prof, seg));
    } else if (type == "chess_piece") {
        keys({"piece", "height", "segments", "detail"});
        const json* pc = r.find(o, "piece");
        const std::string q = Reader::at(p, "piece");
        if (!pc) r.fail(q, "required key missing");
        const std::string ps = r.string(*pc, q);
        pg::ChessPiece piece;
        if (!pg::parse_chess_piece(ps, piece))
            r.fail(q, "unknown piece \"" + ps + "\" (expected pawn, rook, bishop, queen, king)");
        const double h = r.num(o, p, "height", 1.0, 0.0, true, HUGE_VAL, false);
        const int seg = int(r.integer(o, p, "segments", 32, 3, pg::kMaxLatheSegments));
        const int detail = int(r.integer(o, p, "detail", 8, 1, pg::kMaxChessDetail));
        one(pg::make_chess_piece(piece, h, seg, detail));
    } else if (type == "skinned_tube") {
        keys({"length", "radius", "taper", "segments", "rings", "bones", "blend", "bend_axis", "pose"});
        pg::SkinnedTubeParams tp;
        tp.length = r.num(o, p, "length", 4.0, 0.0, true, HUGE_VAL, false);
        tp.radius = r.num(o, p, "radius", 0.4, 0.0, true, HUGE_VAL, false);
        tp.taper = r.num(o, p, "taper", 0.3, 0.0, false, 1.0, true);
        tp.segments = int(r.integer(o, p, "segments", 64, 3, pg::kMaxLatheSegments));
        tp.rings = int(r.integer(o, p, "rings", 64, 1, 4096));
        if (2ull * uint64_t(tp.segments) * uint64_t(tp.rings + 1) > pg::kMaxSphereTriangles)
            r.fail(Reader::at(p, "rings"), "tube exceeds " + std::to_string(pg::kMaxSphereTriangles) + " triangles");
        tp.bones = int(r.integer(o, p, "bones", 3, 1, pg::kMaxTubeBones));
        tp.blend = r.num(o, p, "blend", 0.5, 0.0, true, 1.0, false);
        if (const json* ax = r.find(o, "bend_axis")) {
            tp.bend_axis = r.vec3(*ax, Reader::at(p, "bend_axis"));
            if (!(glm::length(tp.bend_axis) > 0.0)) r.fail(Reader::at(p, "bend_axis"), "must be non-zero");
        }
        std::vector<double> pose(size_t(tp.bones), 0.0);
        if (const json* ps = r.find(o, "pose")) pose = read_pose(r, *ps, Reader::at(p, "pose"), tp.bones);
        std::vector<double> pose_close = pose;
        if (mo)
            if (const json* pc = r.find(*mo, "pose_close"))
                pose_close = read_pose(r, *pc, Reader::at(mp, "pose_close"), tp.bones);
        const auto rest = pg::make_skinned_tube_rest(tp);
        one(pg::pose_skinned_tube(tp, *rest, pose));
        if (pose_close != pose) ds.back().mesh_close = pg::pose_skinned_tube(tp, *rest, pose_close);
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
                r.fail(q, std::string("must be a number or [min, max], got ") + json_type_name(*rad));
            }
            if (!(sp.radius_min > 0.0) || sp.radius_min > sp.radius_max) r.fail(q, "need 0 < min <= max");
        }
        sp.segments = int(r.integer(o, p, "segments", 16, 3, pg::kMaxSphereSegments));
        sp.rings = int(r.integer(o, p, "rings", 8, 2, pg::kMaxSphereRings));
        check_sphere(sp.segments, sp.rings);
        if (mo && (mo->contains("speed") || mo->contains("static_fraction") || mo->contains("planar") ||
                   mo->contains("seed"))) {
            pg::SphereFieldMotion& m = sp.motion;
            m.enabled = true;
            const json* spd = r.find(*mo, "speed");
            const std::string q = Reader::at(mp, "speed");
            if (!spd) r.fail(q, "required key missing (with static_fraction, planar or seed)");
            if (spd->is_number()) {
                m.speed_min = m.speed_max = r.number(*spd, q);
            } else if (spd->is_array()) {
                const auto v = r.numbers(*spd, q, 2);
                m.speed_min = v[0];
                m.speed_max = v[1];
            } else {
                r.fail(q, std::string("must be a number or [min, max], got ") + json_type_name(*spd));
            }
            if (!(m.speed_min >= 0.0) || m.speed_min > m.speed_max) r.fail(q, "need 0 <= min <= max");
            m.static_fraction = r.num(*mo, mp, "static_fraction", 0.0, 0.0, false, 1.0, false);
            m.planar = r.boolean(*mo, mp, "planar", false);
            m.seed = uint32_t(r.integer(*mo, mp, "seed", 1, 0, 4294967295ll));
        }
        ds = pg::make_sphere_field(sp, st, name);
    } else {
        r.fail(Reader::at(p, "type"), "unknown object type \"" + type +
                                          "\" (expected plane, grid, box, sphere, terrain, sphere_field, lathe, "
                                          "chess_piece, skinned_tube)");
    }

    // ---- place, deform ----------------------------------------------------------
    const json* df = mo ? r.find(*mo, "deform") : nullptr;
    for (auto& d : ds) {
        d.model = M * d.model;
        d.model_close = M_close * d.model_close;
        d.rigid_motion = d.model_close != d.model;
        if (df) {
            const std::string q = Reader::at(mp, "deform");
            const pg::Deform def = read_deform(r, *df, q);
            try {
                d.mesh_close = pg::apply_deform(d.mesh_close ? *d.mesh_close : *d.mesh, def);
            } catch (const std::invalid_argument& e) {
                std::string w = e.what();
                if (w.compare(0, 8, "deform: ") == 0) w = w.substr(8);
                r.fail(q, w);
            }
        }
        if (d.mesh_close && d.mesh_close->positions == d.mesh->positions) d.mesh_close.reset();
        scene.draws.push_back(std::move(d));
    }
}

// Thin lens: aperture radius, focus distance (or a point to focus on), aspect.
struct LensSpec {
    Lens lens;
    bool has_focus_point = false;
    glm::dvec3 focus_point{0.0};
};

LensSpec read_lens(const Reader& r, const json& o, const std::string& p) {
    r.object(o, p);
    r.keys(o, p, {"aperture_radius", "f_number", "focal_length", "focus_distance", "focus_point", "aspect"});
    LensSpec s;
    const bool ar = o.contains("aperture_radius"), fn = o.contains("f_number"), fl = o.contains("focal_length");
    if (ar && (fn || fl))
        r.fail(Reader::at(p, fn ? "f_number" : "focal_length"), "not allowed together with aperture_radius");
    if (fn != fl) r.fail(Reader::at(p, fn ? "focal_length" : "f_number"), "required with " +
                                                                               std::string(fn ? "f_number" : "focal_length"));
    if (ar) s.lens.aperture_radius = r.num(o, p, "aperture_radius", 0.0, 0.0, false, HUGE_VAL, false);
    if (fn) {
        const double N = r.num(o, p, "f_number", 1.0, 0.0, true, HUGE_VAL, false);
        const double f = r.num(o, p, "focal_length", 1.0, 0.0, true, HUGE_VAL, false);
        s.lens.aperture_radius = f / (2.0 * N);
        if (!std::isfinite(s.lens.aperture_radius)) r.fail(Reader::at(p, "focal_length"), "aperture is not finite");
    }
    if (o.contains("focus_distance") && o.contains("focus_point"))
        r.fail(Reader::at(p, "focus_point"), "not allowed together with focus_distance");
    if (o.contains("focus_distance")) s.lens.focus_distance = r.num(o, p, "focus_distance", 0.0, 0.0, true, HUGE_VAL, false);
    if (const json* fp = r.find(o, "focus_point")) {
        s.focus_point = r.vec3(*fp, Reader::at(p, "focus_point"));
        s.has_focus_point = true;
    }
    if (s.lens.aperture_radius > 0.0 && !o.contains("focus_distance") && !s.has_focus_point)
        r.fail(Reader::at(p, "focus_distance"), "required when the aperture is > 0 (or give focus_point)");
    s.lens.aspect = r.num(o, p, "aspect", 1.0, 0.0, true, HUGE_VAL, false);
    return s;
}

// Resolves a focus point against the camera at shutter open.
void apply_lens(const Reader& r, const LensSpec& ls, const std::string& p, Camera& cam) {
    cam.lens = ls.lens;
    if (ls.has_focus_point) {
        const double d = -(cam.view * glm::dvec4(ls.focus_point, 1.0)).z;
        if (!(d > 0.0) || !std::isfinite(d)) r.fail(Reader::at(p, "focus_point"), "not in front of the camera");
        cam.lens.focus_distance = d;
    }
}

// position / target / up of an explicit camera pose.
struct Pose {
    glm::dvec3 eye, target, up;
};

glm::dmat4 pose_view(const Reader& r, const Pose& s, const std::string& p) {
    const glm::dvec3 dir = s.target - s.eye;
    if (!(glm::length(dir) > 0.0)) r.fail(Reader::at(p, "target"), "must differ from " + Reader::at(p, "position"));
    if (!(glm::length(s.up) > 0.0)) r.fail(Reader::at(p, "up"), "must be non-zero");
    if (!(glm::length(glm::cross(glm::normalize(dir), glm::normalize(s.up))) > 1e-9))
        r.fail(Reader::at(p, "up"), "parallel to the view direction");
    return make_look_at(s.eye, s.target, s.up);
}

}  // namespace

Scene load_scene_json_text(const std::string& text, const std::string& base_dir, const std::string& file) {
    const Reader r(file);
    const json root = parse_json_strict(text, file);
    r.object(root, "");
    r.keys(root, "", {"name", "description", "width", "height", "shutter", "camera", "objects"});

    Scene scene;
    scene.source = file;
    scene.name = file.empty() || file == "<embedded>" ? "default" : file_stem(file);
    if (const json* n = r.find(root, "name")) scene.name = r.string(*n, "name");
    if (const json* d = r.find(root, "description")) r.string(*d, "description");
    scene.width = int(r.integer(root, "", "width", 640, 1, 16384));
    scene.height = int(r.integer(root, "", "height", 360, 1, 16384));
    const double aspect = double(scene.width) / double(scene.height);

    // ---- shutter ------------------------------------------------------------------
    if (const json* sh = r.find(root, "shutter")) {
        r.object(*sh, "shutter");
        r.keys(*sh, "shutter", {"open", "close"});
        scene.shutter_open = r.num(*sh, "shutter", "open", 0.0, -HUGE_VAL, false, HUGE_VAL, false);
        scene.shutter_close = r.num(*sh, "shutter", "close", scene.shutter_open, -HUGE_VAL, false, HUGE_VAL, false);
        if (!(scene.shutter_close >= scene.shutter_open)) r.fail("shutter.close", "must be >= shutter.open");
    }

    // ---- camera (parsed before objects so its errors come first) ------------
    const json* cam = r.find(root, "camera");
    bool cam_explicit = false, cam_gltf = false;
    int cam_gltf_index = -1, cam_gltf_object = -1;
    Camera explicit_cam;
    LensSpec lens;
    if (cam) {
        r.object(*cam, "camera");
        if (cam->contains("gltf")) {
            r.keys(*cam, "camera", {"gltf", "object", "lens"});
            cam_gltf = true;
            cam_gltf_index = int(r.integer((*cam)["gltf"], "camera.gltf", 0, std::numeric_limits<int32_t>::max()));
            cam_gltf_object = int(r.integer(*cam, "camera", "object", -1, 0, std::numeric_limits<int32_t>::max()));
        } else {
            r.keys(*cam, "camera", {"position", "target", "up", "yfov_deg", "znear", "zfar", "close", "lens"});
            if (!cam->contains("position")) r.fail("camera.position", "required key missing");
            if (!cam->contains("target")) r.fail("camera.target", "required key missing");
            Pose open;
            open.eye = r.vec3((*cam)["position"], "camera.position");
            open.target = r.vec3((*cam)["target"], "camera.target");
            open.up = glm::dvec3(0.0, 1.0, 0.0);
            if (const json* u = r.find(*cam, "up")) open.up = r.vec3(*u, "camera.up");
            const double yfov = r.num(*cam, "camera", "yfov_deg", 45.0, 0.0, true, 180.0, true) * (kPi / 180.0);
            const double zn = r.num(*cam, "camera", "znear", 0.1, 0.0, true, HUGE_VAL, false);
            const double zf = r.num(*cam, "camera", "zfar", 0.0, 0.0, false, HUGE_VAL, false);
            if (zf != 0.0 && !(zf > zn)) r.fail("camera.zfar", "must be 0 (infinite) or > znear");
            explicit_cam.view = pose_view(r, open, "camera");
            explicit_cam.view_close = explicit_cam.view;
            if (const json* cl = r.find(*cam, "close")) {
                r.object(*cl, "camera.close");
                r.keys(*cl, "camera.close", {"position", "target", "up"});
                Pose close = open;
                if (const json* v = r.find(*cl, "position")) close.eye = r.vec3(*v, "camera.close.position");
                if (const json* v = r.find(*cl, "target")) close.target = r.vec3(*v, "camera.close.target");
                if (const json* v = r.find(*cl, "up")) close.up = r.vec3(*v, "camera.close.up");
                explicit_cam.view_close = pose_view(r, close, "camera.close");
            }
            explicit_cam.moving = explicit_cam.view_close != explicit_cam.view;
            explicit_cam.proj = make_perspective_d3d(yfov, aspect, zn, zf);
            explicit_cam.znear = zn;
            explicit_cam.zfar = zf;
            explicit_cam.yfov_rad = yfov;
            cam_explicit = true;
        }
        if (const json* l = r.find(*cam, "lens")) lens = read_lens(r, *l, "camera.lens");
    }

    // ---- objects -------------------------------------------------------------
    const json* objs = r.find(root, "objects");
    if (!objs) r.fail("objects", "required key missing");
    if (!objs->is_array()) r.fail("objects", std::string("must be an array, got ") + json_type_name(*objs));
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
        ShaderState sh;
        bool cull_set = false;
        if (const json* s = r.find(o, "state")) {
            st = read_state(r, *s, p + ".state", &cull_set);
            sh = read_shader(r, *s, p + ".state", base_dir);
        }
        const size_t first_draw = scene.draws.size();
        std::string name;
        if (const json* n = r.find(o, "name")) name = r.string(*n, p + ".name");
        if (gl) {
            r.keys(o, p, {"gltf", "name", "transform", "state", "motion", "animation"});
            const std::string rel = r.string(*gl, p + ".gltf");
            if (rel.empty()) r.fail(p + ".gltf", "empty path");
            const std::string path = join_path(base_dir, rel);
            GltfOptions go;
            go.root = M;
            if (const json* mo = r.find(o, "motion")) {
                r.object(*mo, p + ".motion");
                r.keys(*mo, p + ".motion", {"transform_close"});
                if (const json* tc = r.find(*mo, "transform_close"))
                    go.root_close = read_transform(r, *tc, p + ".motion.transform_close");
            }
            if (const json* an = r.find(o, "animation")) {
                const std::string q = p + ".animation";
                if (an->is_boolean())
                    go.animation = an->get<bool>() ? kAllAnimations : kNoAnimation;
                else if (an->is_string()) {
                    go.animation_name = an->get<std::string>();
                    if (go.animation_name.empty()) r.fail(q, "empty animation name");
                } else if (an->is_number_integer())
                    go.animation = int(r.integer(*an, q, 0, std::numeric_limits<int32_t>::max()));
                else
                    r.fail(q, std::string("must be an index, a name or a boolean, got ") + json_type_name(*an));
            }
            go.time_open = scene.shutter_open;
            go.time_close = scene.shutter_close;
            go.state = st;
            go.cull_override = cull_set;
            go.name_prefix = name.empty() ? file_stem(path) : name;
            try {
                gltf_results[i] = append_gltf(path, go, scene);
            } catch (const GltfOptionError& e) {
                throw input_error(file, p + ".animation", path + ": " + e.detail);
            } catch (const InputError& e) {
                throw input_error(file, p + ".gltf", e.what());
            }
            gltf_paths[i] = path;
            if (first_gltf < 0) first_gltf = int(i);
        } else {
            const std::string type = r.string(*ty, p + ".type");
            procedural_object(r, o, p, type, M, st, name.empty() ? p + ":" + type : name, scene);
        }
        for (size_t k = first_draw; k < scene.draws.size(); ++k) scene.draws[k].shader = sh;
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
    apply_lens(r, lens, "camera.lens", scene.camera);
    return scene;
}

}  // namespace stochz
