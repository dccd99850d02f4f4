// Motion and defocus inputs: keyframe samplers and slerp (hand-computed
// values), glTF animation channels, skins and morph targets (generated files
// and the real Khronos samples, against plain hand evaluation of the file's
// numbers), scene JSON shutter / camera close / lens / motion keys, the
// procedural motion generators (lathe, chess pieces, deformers, skinned tube,
// moving sphere field) and the motion/defocus scenes in scenes/.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "rtl_models/animation.h"
#include "rtl_models/errors.h"
#include "testbench/unit/loader_test_util.h"
#include "rtl_models/gltf_loader.h"
#include "rtl_models/procedural.h"
#include "rtl_models/scene.h"

using namespace stochz;
using nlohmann::json;

namespace {

using namespace loader_test;

const std::string kAnimData = kSrc + "/testbench/data/anim/";
const double kPi = 3.14159265358979323846;

std::string write_temp(const std::string& name, const std::string& text) {
    return write_temp_file("stochz_anim", name, text);
}

// A glTF under construction: one buffer, one bufferView per accessor.
struct GltfBuild {
    std::string buf;
    json g;
    GltfBuild() {
        g["asset"] = {{"version", "2.0"}};
        g["bufferViews"] = json::array();
        g["accessors"] = json::array();
    }
    template <class T>
    int add(const std::vector<T>& v, int component_type, const char* type, size_t ncomp) {
        while (buf.size() % 4) buf += '\0';
        const size_t off = buf.size();
        buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
        g["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", off}, {"byteLength", v.size() * sizeof(T)}});
        g["accessors"].push_back({{"bufferView", g["bufferViews"].size() - 1},
                                  {"componentType", component_type},
                                  {"count", v.size() / ncomp},
                                  {"type", type}});
        return int(g["accessors"].size() - 1);
    }
    int floats(const std::vector<float>& v, const char* type, size_t ncomp) { return add(v, 5126, type, ncomp); }
    int u16(const std::vector<uint16_t>& v, const char* type, size_t ncomp) { return add(v, 5123, type, ncomp); }
    // Triangle (0,0,0) (1,0,0) (0,1,0) as meshes[0] (returns its POSITION accessor).
    int triangle_mesh() {
        const int pos = floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
        g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}}};
        return pos;
    }
    // Appends a channel (+ its sampler) to animations[0].
    void channel(int node, const char* path, const std::vector<float>& times, const std::vector<float>& values,
                 const char* type, size_t ncomp, const char* interp = "LINEAR") {
        const int in = floats(times, "SCALAR", 1), out = floats(values, type, ncomp);
        if (!g.contains("animations")) g["animations"] = {{{"channels", json::array()}, {"samplers", json::array()}}};
        json& a = g["animations"][0];
        a["samplers"].push_back({{"input", in}, {"output", out}, {"interpolation", interp}});
        a["channels"].push_back({{"sampler", a["samplers"].size() - 1}, {"target", {{"node", node}, {"path", path}}}});
    }
    std::string write(const std::string& name) {
        json h = g;
        h["buffers"] = {{{"byteLength", buf.size()}, {"uri", "data:application/octet-stream;base64," + base64(buf)}}};
        return write_temp(name + ".gltf", h.dump());
    }
};

// Scene JSON with an explicit camera, the given shutter and objects.
Scene scene_with(const std::string& objects, double open, double close, const std::string& camera_extra = "") {
    const std::string text = R"({"shutter": {"open": )" + std::to_string(open) + R"(, "close": )" +
                             std::to_string(close) +
                             R"(}, "camera": {"position": [0, 0, 10], "target": [0, 0, 0])" + camera_extra +
                             R"(}, "objects": )" + objects + "}";
    return load_scene_json_text(text, "", "motion.json");
}

std::string gltf_object(const std::string& path, const std::string& extra = "") {
    return R"([{"gltf": ")" + path + "\"" + extra + "}]";
}

void expect_mat_near(const glm::dmat4& a, const glm::dmat4& b, double tol) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], tol) << "element [" << c << "][" << r << "]";
}

void expect_vec_near(const glm::dvec3& a, const glm::dvec3& b, double tol) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

glm::dmat4 rot(double deg, const glm::dvec3& axis) { return glm::rotate(glm::dmat4(1.0), deg * kPi / 180.0, axis); }
glm::dmat4 tr(double x, double y, double z) { return glm::translate(glm::dmat4(1.0), glm::dvec3(x, y, z)); }
glm::dvec3 xf(const glm::dmat4& m, const glm::dvec3& p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }

double signed_volume(const Mesh& m) {
    double v = 0.0;
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        const glm::dvec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                         c = m.positions[m.indices[3 * t + 2]];
        v += glm::dot(a, glm::cross(b, c));
    }
    return v / 6.0;
}

// Every directed edge appears once and its reverse once: closed, consistently oriented.
bool closed_and_oriented(const Mesh& m) {
    std::map<std::pair<uint32_t, uint32_t>, int> e;
    for (size_t t = 0; t < m.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) ++e[{m.indices[3 * t + k], m.indices[3 * t + (k + 1) % 3]}];
    for (const auto& kv : e)
        if (kv.second != 1 || e.count({kv.first.second, kv.first.first}) == 0 ||
            e[{kv.first.second, kv.first.first}] != 1)
            return false;
    return true;
}

anim::Sampler sampler(std::vector<double> times, std::vector<double> values, size_t width,
                      anim::Interpolation in = anim::Interpolation::Linear, bool quat = false) {
    anim::Sampler s;
    s.times = std::move(times);
    s.values = std::move(values);
    s.width = width;
    s.interpolation = in;
    s.quaternion = quat;
    EXPECT_EQ(anim::check_sampler(s), "");
    return s;
}

double at1(const anim::Sampler& s, double t) { return anim::sample(s, t)[0]; }

}  // namespace

// ============================================================================
// Samplers and slerp (hand-computed values)
// ============================================================================
TEST(AnimSampler, LinearInterpolatesAndClamps) {
    const auto s = sampler({0.0, 1.0, 3.0}, {0.0, 10.0, 30.0}, 1);
    EXPECT_DOUBLE_EQ(at1(s, 0.5), 5.0);
    EXPECT_DOUBLE_EQ(at1(s, 1.0), 10.0);  // exactly on a keyframe
    EXPECT_DOUBLE_EQ(at1(s, 2.0), 20.0);
    EXPECT_DOUBLE_EQ(at1(s, 2.5), 25.0);
    EXPECT_DOUBLE_EQ(at1(s, -1.0), 0.0);  // before the first keyframe
    EXPECT_DOUBLE_EQ(at1(s, 7.0), 30.0);  // after the last
    const auto v = sampler({2.0, 4.0}, {1, 2, 3, 5, 2, -1}, 3);
    const auto r = anim::sample(v, 2.5);  // u = 0.25
    EXPECT_DOUBLE_EQ(r[0], 2.0);
    EXPECT_DOUBLE_EQ(r[1], 2.0);
    EXPECT_DOUBLE_EQ(r[2], 2.0);
    const auto one = sampler({1.0}, {7.0}, 1);  // a single keyframe is constant
    EXPECT_DOUBLE_EQ(at1(one, 0.0), 7.0);
    EXPECT_DOUBLE_EQ(at1(one, 9.0), 7.0);
}

TEST(AnimSampler, StepHoldsTheKeyframeAtOrBefore) {
    const auto s = sampler({0.0, 1.0, 2.0}, {1.0, 2.0, 3.0}, 1, anim::Interpolation::Step);
    EXPECT_DOUBLE_EQ(at1(s, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(at1(s, 0.999), 1.0);
    EXPECT_DOUBLE_EQ(at1(s, 1.0), 2.0);
    EXPECT_DOUBLE_EQ(at1(s, 1.5), 2.0);
    EXPECT_DOUBLE_EQ(at1(s, 2.0), 3.0);
    EXPECT_DOUBLE_EQ(at1(s, 10.0), 3.0);
    EXPECT_DOUBLE_EQ(at1(s, -5.0), 1.0);
}

TEST(AnimSampler, CubicSplineUsesScaledTangents) {
    // Keyframes at t = 1 and 3 (td = 2), each (in-tangent, value, out-tangent).
    // The in-tangent of the first and the out-tangent of the last are unused.
    const auto s = sampler({1.0, 3.0}, {99.0, 1.0, 0.5, -1.0, 4.0, 99.0}, 1, anim::Interpolation::CubicSpline);
    // s = 0.5: h00 = 0.5, h10 = 0.125, h01 = 0.5, h11 = -0.125
    //   p = 0.5*1 + 2*0.125*0.5 + 0.5*4 + 2*(-0.125)*(-1) = 2.875
    EXPECT_NEAR(at1(s, 2.0), 2.875, 1e-15);
    // s = 0.25: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875
    //   p = 0.84375 + 2*0.140625*0.5 + 0.15625*4 + 2*0.046875 = 1.703125
    EXPECT_NEAR(at1(s, 1.5), 1.703125, 1e-15);
    // Slopes at the keyframes are the tangents per second (scaled by td).
    const double e = 1e-6;
    EXPECT_NEAR((at1(s, 1.0 + e) - at1(s, 1.0)) / e, 0.5, 1e-5);
    EXPECT_NEAR((at1(s, 3.0) - at1(s, 3.0 - e)) / e, -1.0, 1e-5);
    EXPECT_DOUBLE_EQ(at1(s, 0.0), 1.0);  // clamps to the values, not the tangents
    EXPECT_DOUBLE_EQ(at1(s, 5.0), 4.0);
    // Hermite reproduces a cubic with exact tangents: f(t) = t^3 on [0, 2].
    const auto c = sampler({0.0, 2.0}, {0.0, 0.0, 0.0, 12.0, 8.0, 12.0}, 1, anim::Interpolation::CubicSpline);
    for (double t : {0.25, 0.5, 1.0, 1.5, 1.9}) EXPECT_NEAR(at1(c, t), t * t * t, 1e-12) << t;
}

TEST(AnimSampler, LinearRotationIsShortestPathSlerp) {
    const double h = std::sqrt(0.5);
    // Identity -> 90 degrees about z: halfway is 45 degrees (x, y, z, w).
    const auto s = sampler({0.0, 1.0}, {0, 0, 0, 1, 0, 0, h, h}, 4, anim::Interpolation::Linear, true);
    auto q = anim::sample(s, 0.5);
    EXPECT_NEAR(q[2], std::sin(kPi / 8), 1e-15);
    EXPECT_NEAR(q[3], std::cos(kPi / 8), 1e-15);
    q = anim::sample(s, 0.25);  // constant angular speed: 22.5 degrees
    EXPECT_NEAR(q[2], std::sin(kPi / 16), 1e-15);
    EXPECT_NEAR(q[3], std::cos(kPi / 16), 1e-15);
    // The same rotation written as -q takes the short way too.
    const auto n = sampler({0.0, 1.0}, {0, 0, 0, 1, 0, 0, -h, -h}, 4, anim::Interpolation::Linear, true);
    q = anim::sample(n, 0.5);
    EXPECT_NEAR(q[2], std::sin(kPi / 8), 1e-15);
    EXPECT_NEAR(q[3], std::cos(kPi / 8), 1e-15);
    // Non-unit keyframes are normalised; a large angle (170 deg about x) is not a lerp.
    const double a = 170.0 * kPi / 180.0;
    const auto big = sampler({0.0, 2.0}, {0, 0, 0, 3, 2 * std::sin(a / 2), 0, 0, 2 * std::cos(a / 2)}, 4,
                             anim::Interpolation::Linear, true);
    q = anim::sample(big, 0.5);  // s = 0.25 -> 42.5 degrees
    EXPECT_NEAR(q[0], std::sin(a / 8), 1e-14);
    EXPECT_NEAR(q[3], std::cos(a / 8), 1e-14);
    EXPECT_NEAR(q[0] * q[0] + q[3] * q[3], 1.0, 1e-15);
}

TEST(AnimSampler, SlerpShortest) {
    const glm::dquat id(1, 0, 0, 0);
    const glm::dquat z90(std::cos(kPi / 4), 0, 0, std::sin(kPi / 4));  // w, x, y, z
    glm::dquat r = anim::slerp_shortest(id, z90, 0.0);
    EXPECT_NEAR(r.w, 1.0, 1e-15);
    r = anim::slerp_shortest(id, z90, 1.0);
    EXPECT_NEAR(r.z, std::sin(kPi / 4), 1e-15);
    r = anim::slerp_shortest(id, -z90, 0.5);  // -z90 is the same rotation
    EXPECT_NEAR(r.w, std::cos(kPi / 8), 1e-15);
    EXPECT_NEAR(r.z, std::sin(kPi / 8), 1e-15);
    // Nearly parallel inputs: normalised result, no NaN.
    const glm::dquat tiny(std::cos(1e-9), 0, std::sin(1e-9), 0);
    r = anim::slerp_shortest(id, tiny, 0.5);
    EXPECT_NEAR(glm::length(r), 1.0, 1e-15);
    EXPECT_NEAR(r.y, std::sin(0.5e-9), 1e-15);
}

TEST(AnimSampler, CubicRotationIsNormalisedAndStepRotationIsAKey) {
    const double h = std::sqrt(0.5);
    // Zero tangents, identity -> 90 about y: the Hermite blend of the components, normalised.
    const auto s = sampler({0.0, 1.0}, {0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, h, 0, h, 0, 0, 0, 0}, 4,
                           anim::Interpolation::CubicSpline, true);
    const auto q = anim::sample(s, 0.5);  // h00 = h01 = 0.5: (0, h/2, 0, (1+h)/2) normalised
    const double len = std::sqrt(0.25 * h * h + 0.25 * (1 + h) * (1 + h));
    EXPECT_NEAR(q[1], 0.5 * h / len, 1e-15);
    EXPECT_NEAR(q[3], 0.5 * (1 + h) / len, 1e-15);
    const auto st = sampler({0.0, 1.0}, {0, 0, 0, 2, 0, h, 0, h}, 4, anim::Interpolation::Step, true);
    const auto k = anim::sample(st, 0.7);
    EXPECT_DOUBLE_EQ(k[3], 1.0);  // the first key, normalised
}

TEST(AnimSampler, CheckSamplerNamesTheProblem) {
    anim::Sampler s;
    s.width = 3;
    s.times = {0.0, 1.0};
    s.values = {0, 0, 0};
    EXPECT_NE(anim::check_sampler(s).find("needs 6"), std::string::npos);
    s.values = {0, 0, 0, 1, 1, 1};
    EXPECT_EQ(anim::check_sampler(s), "");
    s.times = {1.0, 1.0};
    EXPECT_NE(anim::check_sampler(s).find("strictly increasing"), std::string::npos);
    s.times = {0.0, 1.0};
    s.values[4] = std::nan("");
    EXPECT_NE(anim::check_sampler(s).find("not finite"), std::string::npos);
    s.interpolation = anim::Interpolation::CubicSpline;
    s.times = {0.0};
    s.values = {0, 0, 0, 1, 1, 1, 0, 0, 0};
    EXPECT_NE(anim::check_sampler(s).find("at least 2"), std::string::npos);
    anim::Sampler q;
    q.width = 4;
    q.quaternion = true;
    q.times = {0.0};
    q.values = {0, 0, 0, 0};
    EXPECT_NE(anim::check_sampler(q).find("zero quaternion"), std::string::npos);
    anim::Interpolation i;
    EXPECT_TRUE(anim::parse_interpolation("CUBICSPLINE", i));
    EXPECT_EQ(i, anim::Interpolation::CubicSpline);
    EXPECT_FALSE(anim::parse_interpolation("linear", i));  // glTF spelling only
}

// ============================================================================
// glTF animation channels (generated files)
// ============================================================================
TEST(GltfAnimation, TrsChannelsAtShutterOpenAndClose) {
    GltfBuild b;
    b.triangle_mesh();
    b.g["nodes"] = {{{"children", {1}}}, {{"mesh", 0}}};
    b.g["scenes"] = {{{"nodes", {0}}}};
    const float h = float(std::sqrt(0.5));
    b.channel(0, "translation", {0, 1}, {0, 0, 0, 4, 0, 0}, "VEC3", 3);
    b.channel(1, "rotation", {0, 1}, {0, 0, 0, 1, 0, h, 0, h}, "VEC4", 4);
    b.channel(1, "scale", {0, 0.5f}, {1, 1, 1, 2, 2, 2}, "VEC3", 3, "STEP");
    const Scene s = scene_with(gltf_object(b.write("trs")), 0.25, 0.75);
    ASSERT_EQ(s.draws.size(), 1u);
    const Draw& d = s.draws[0];
    // open t = 0.25: parent x = 1, child 22.5 deg about y, scale 1 (STEP before 0.5)
    expect_mat_near(d.model, tr(1, 0, 0) * rot(22.5, {0, 1, 0}), 1e-6);
    // close t = 0.75: parent x = 3, child 67.5 deg, scale 2
    expect_mat_near(d.model_close, tr(3, 0, 0) * rot(67.5, {0, 1, 0}) * glm::scale(glm::dmat4(1.0), glm::dvec3(2.0)),
                    1e-6);
    EXPECT_TRUE(d.rigid_motion);
    EXPECT_EQ(d.mesh_close, nullptr);  // rigid: the mesh is shared
    EXPECT_TRUE(s.has_motion());
    EXPECT_FALSE(s.camera.moving);
    EXPECT_DOUBLE_EQ(s.shutter_open, 0.25);
    EXPECT_DOUBLE_EQ(s.shutter_close, 0.75);
}

TEST(GltfAnimation, CubicSplineTranslationAndClamping) {
    GltfBuild b;
    b.triangle_mesh();
    b.g["nodes"] = {{{"mesh", 0}}};
    b.channel(0, "translation", {1, 3}, {99, 0, 0, 1, 0, 0, 0.5f, 0, 0, -1, 0, 0, 4, 0, 0, 99, 0, 0}, "VEC3", 3,
              "CUBICSPLINE");
    const std::string path = b.write("cubic");
    const Scene s = scene_with(gltf_object(path), 1.5, 2.0);
    EXPECT_NEAR(s.draws[0].model[3].x, 1.703125, 1e-12);  // see AnimSampler.CubicSplineUsesScaledTangents
    EXPECT_NEAR(s.draws[0].model_close[3].x, 2.875, 1e-12);
    // Past the last keyframe: both ends clamp to 4, so nothing moves.
    const Scene late = scene_with(gltf_object(path), 5.0, 6.0);
    EXPECT_EQ(late.draws[0].model[3].x, 4.0);
    EXPECT_FALSE(late.draws[0].rigid_motion);
    EXPECT_FALSE(late.has_motion());
    // Bare file: shutter 0..0, the pose at t = 0 (before the first key: value 1).
    const Scene bare = load_scene_file(path);
    EXPECT_EQ(bare.draws[0].model[3].x, 1.0);
    EXPECT_FALSE(bare.has_motion());
    EXPECT_EQ(bare.shutter_open, 0.0);
    EXPECT_EQ(bare.shutter_close, 0.0);
}

TEST(GltfAnimation, SelectionByIndexNameAllOrNone) {
    // slide.gltf: "slide" moves x 0 -> 2 over [0, 1] (LINEAR); "lift" sets
    // the same translation to (0, 1, 0) from t = 0.5 (STEP).
    const std::string path = kAnimData + "slide.gltf";
    const Scene a0 = scene_with(gltf_object(path, R"(, "animation": 0)"), 0.0, 1.0);
    EXPECT_EQ(glm::dvec3(a0.draws[0].model[3]), glm::dvec3(0, 0, 0));
    EXPECT_EQ(glm::dvec3(a0.draws[0].model_close[3]), glm::dvec3(2, 0, 0));
    const Scene lift = scene_with(gltf_object(path, R"(, "animation": "lift")"), 0.0, 1.0);
    EXPECT_EQ(glm::dvec3(lift.draws[0].model_close[3]), glm::dvec3(0, 1, 0));
    const Scene all = scene_with(gltf_object(path), 0.0, 1.0);  // later animations win on the same target
    EXPECT_EQ(glm::dvec3(all.draws[0].model_close[3]), glm::dvec3(0, 1, 0));
    const Scene none = scene_with(gltf_object(path, R"(, "animation": false)"), 0.0, 1.0);
    EXPECT_FALSE(none.has_motion());
    const Scene also_all = scene_with(gltf_object(path, R"(, "animation": true)"), 0.0, 1.0);
    EXPECT_EQ(also_all.draws[0].model_close, all.draws[0].model_close);
    // Selection errors name the scene key, the file and the choices.
    expect_input_error([&] { scene_with(gltf_object(path, R"(, "animation": 5)"), 0, 1); },
                       {"motion.json: objects[0].animation: ", "slide.gltf", "index 5 out of range (2 animations)"});
    expect_input_error([&] { scene_with(gltf_object(path, R"(, "animation": "run")"), 0, 1); },
                       {"objects[0].animation", "no animation named \"run\"", "\"slide\", \"lift\""});
    // The library call reports the same through GltfOptionError.
    Scene sc;
    GltfOptions o;
    o.animation = 7;
    EXPECT_THROW(append_gltf(path, o, sc), GltfOptionError);
    GltfOptions ok;
    ok.time_close = 1.0;
    const GltfResult r = append_gltf(path, ok, sc);
    EXPECT_EQ(r.animation_names, (std::vector<std::string>{"slide", "lift"}));
    EXPECT_EQ(r.animations_applied, (std::vector<int>{0, 1}));
    EXPECT_EQ(r.moving_draws, 1u);
}

TEST(GltfAnimation, RootTransformAtCloseAndCameraNodeAnimation) {
    GltfBuild b;
    b.triangle_mesh();
    b.g["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}};
    b.g["nodes"] = {{{"mesh", 0}}, {{"camera", 0}, {"translation", {0, 0, 10}}}};
    b.g["scenes"] = {{{"nodes", {0, 1}}}};
    b.channel(1, "translation", {0, 1}, {0, 0, 10, 2, 0, 10}, "VEC3", 3);
    const std::string path = b.write("cam");
    const std::string text = R"({"shutter": {"open": 0, "close": 0.5}, "camera": {"gltf": 0},
        "objects": [{"gltf": ")" + path + R"(", "transform": {"translate": [0, 1, 0]},
                     "motion": {"transform_close": {"translate": [0, 1, 0]}}}]})";
    const Scene s = load_scene_json_text(text, "", "cam.json");
    const glm::dvec3 eye0(glm::inverse(s.camera.view)[3]), eye1(glm::inverse(s.camera.view_close)[3]);
    expect_vec_near(eye0, glm::dvec3(0, 1, 10), 1e-12);
    expect_vec_near(eye1, glm::dvec3(1, 1, 10), 1e-12);
    EXPECT_TRUE(s.camera.moving);
    EXPECT_FALSE(s.draws[0].moving());  // same root at both ends, mesh not animated
    EXPECT_TRUE(s.has_motion());        // through the camera
    // A different root at close moves every draw and the camera node with it.
    const std::string t2 = R"({"shutter": {"open": 0, "close": 0}, "camera": {"gltf": 0},
        "objects": [{"gltf": ")" + path + R"(", "motion": {"transform_close": {"translate": [0, 0, -3]}}}]})";
    const Scene m = load_scene_json_text(t2, "", "cam2.json");
    EXPECT_TRUE(m.draws[0].rigid_motion);
    EXPECT_EQ(glm::dvec3(m.draws[0].model_close[3]), glm::dvec3(0, 0, -3));
    expect_vec_near(glm::dvec3(glm::inverse(m.camera.view_close)[3]), glm::dvec3(0, 0, 7), 1e-12);
}

// ============================================================================
// Skins and morph targets
// ============================================================================
TEST(GltfSkin, TwoJointsTwoSetsNormalisedWeightsAndBindMatrices) {
    GltfBuild b;
    const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int j0 = b.u16({0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0}, "VEC4", 4);
    const int w0 = b.floats({1, 0, 0, 0, 2, 2, 0, 0, 1, 0, 0, 0}, "VEC4", 4);  // vertex 1 sums to 4
    const int j1 = b.u16({0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0}, "VEC4", 4);
    const int w1 = b.floats({0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0}, "VEC4", 4);  // vertex 2: joint 1 via set 1
    const int ibm = b.floats({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -1, 0, 0, 1,  // T(-1, 0, 0)
                              1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1},  // identity
                             "MAT4", 16);
    b.g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}, {"JOINTS_0", j0}, {"WEIGHTS_0", w0},
                                                        {"JOINTS_1", j1}, {"WEIGHTS_1", w1}}}}}}}};
    const double h = std::sqrt(0.5);
    b.g["nodes"] = {{{"mesh", 0}, {"skin", 0}, {"translation", {100, 0, 0}}},  // ignored (skinned)
                    {{"translation", {1, 0, 0}}},
                    {{"translation", {0, 2, 0}}, {"rotation", {0, 0, h, h}}}};
    b.g["skins"] = {{{"joints", {1, 2}}, {"inverseBindMatrices", ibm}}};
    b.g["scenes"] = {{{"nodes", {0, 1, 2}}}};
    b.channel(1, "translation", {0, 1}, {1, 0, 0, 1, 0, 2}, "VEC3", 3);
    const Scene s = scene_with(gltf_object(b.write("skin"), R"(, "transform": {"translate": [0, 0, -5]})"), 0.0, 1.0);
    ASSERT_EQ(s.draws.size(), 1u);
    const Draw& d = s.draws[0];
    // jm0 = T(1,0,0) T(-1,0,0) = I (open), T(0,0,2) (close); jm1 = T(0,2,0) Rz(90).
    // v0 (0,0,0), joint 0 only: (0,0,0) / (0,0,2)
    // v1 (1,0,0), 0.5/0.5: 0.5 (1,0,0) + 0.5 (0,3,0) = (0.5, 1.5, 0) / (0.5, 1.5, 1)
    // v2 (0,1,0), 0.5/0.5 over two sets: 0.5 (0,1,0) + 0.5 (-1,2,0) = (-0.5, 1.5, 0) / (-0.5, 1.5, 1)
    expect_vec_near(d.mesh->positions[0], {0, 0, 0}, 1e-12);
    expect_vec_near(d.mesh->positions[1], {0.5, 1.5, 0}, 1e-12);
    expect_vec_near(d.mesh->positions[2], {-0.5, 1.5, 0}, 1e-12);
    ASSERT_NE(d.mesh_close, nullptr);
    expect_vec_near(d.mesh_close->positions[0], {0, 0, 2}, 1e-12);
    expect_vec_near(d.mesh_close->positions[1], {0.5, 1.5, 1}, 1e-12);
    expect_vec_near(d.mesh_close->positions[2], {-0.5, 1.5, 1}, 1e-12);
    EXPECT_EQ(d.mesh_close->indices, d.mesh->indices);
    // The skinned node's own transform is ignored; the object transform is the model.
    EXPECT_EQ(d.model, tr(0, 0, -5));
    EXPECT_EQ(d.model_close, d.model);
    EXPECT_FALSE(d.rigid_motion);
    EXPECT_TRUE(d.moving());
}

TEST(GltfSkin, SimpleSkinMatchesHandSkinning) {
    SKIP_IF_NO_ASSETS();
    const std::string path = kAssimp + "simple_skin/simple_skin.gltf";
    // From the file: 10 vertices (x in {0, 1}, y = 0, 0.5, ..., 2), joints
    // (0, 1) with weights (1, 0), (.75, .25), (.5, .5), (.25, .75), (0, 1) by
    // row; joints = nodes 1 (translation (0,1,0)) and 2 (its child, rotation
    // animated); both inverse bind matrices = T(-0.5, -1, 0). Rotation keys
    // about z at t = 0.5: (0, 0, 0.383, 0.924), t = 1: (0, 0, 0.707, 0.707).
    const double a_open = 0.5 * (2 * std::atan2(0.383f, 0.924f) + 2 * std::atan2(0.707f, 0.707f));  // t = 0.75
    const double a_close = 2 * std::atan2(0.707f, 0.707f);                                             // t = 1
    auto expected = [](size_t v, double angle) {
        const glm::dvec3 p(double(v % 2), 0.5 * double(v / 2), 0.0);
        const double w1 = 0.25 * double(v / 2), w0 = 1.0 - w1;
        const glm::dmat4 ibm = tr(-0.5, -1, 0);
        const glm::dmat4 jm0 = tr(0, 1, 0) * ibm;
        const glm::dmat4 jm1 = tr(0, 1, 0) * glm::rotate(glm::dmat4(1.0), angle, glm::dvec3(0, 0, 1)) * ibm;
        return w0 * xf(jm0, p) + w1 * xf(jm1, p);
    };
    const Scene s = scene_with(gltf_object(path), 0.75, 1.0);
    ASSERT_EQ(s.draws.size(), 1u);
    const Draw& d = s.draws[0];
    ASSERT_EQ(d.mesh->positions.size(), 10u);
    ASSERT_NE(d.mesh_close, nullptr);
    for (size_t v = 0; v < 10; ++v) {
        SCOPED_TRACE(v);
        expect_vec_near(d.mesh->positions[v], expected(v, a_open), 1e-6);
        expect_vec_near(d.mesh_close->positions[v], expected(v, a_close), 1e-6);
    }
    // The tip (vertex 8, weight 1 on the rotating joint) by the closed form.
    expect_vec_near(d.mesh_close->positions[8], {-0.5 * std::cos(a_close) - std::sin(a_close),
                                                 -0.5 * std::sin(a_close) + std::cos(a_close) + 1.0, 0.0},
                    1e-6);
    // Bare file: t = 0, identity rotation: the bind pose shifted by the IBM x offset.
    const Scene bare = load_scene_file(path);
    EXPECT_FALSE(bare.has_motion());
    for (size_t v = 0; v < 10; ++v) expect_vec_near(bare.draws[0].mesh->positions[v], expected(v, 0.0), 1e-6);
    // Times past the last keyframe (5.5 s) clamp to its identity rotation.
    const Scene late = scene_with(gltf_object(path), 6.0, 7.0);
    EXPECT_FALSE(late.has_motion());
    expect_vec_near(late.draws[0].mesh->positions[8], expected(8, 0.0), 1e-6);
}

TEST(GltfMorph, AnimatedMorphCubeMatchesHandBlend) {
    SKIP_IF_NO_ASSETS();
    const std::string dir = kAssimp + "glTF-Sample-Models/AnimatedMorphCube-glTF/";
    // Plain reading of the file: accessors name bufferViews (no byteOffset,
    // no stride), all FLOAT; POSITION = accessors[2], targets' POSITION = 4
    // and 7, animation input 10, output 11 (2 weights per keyframe).
    std::ifstream jf(dir + "AnimatedMorphCube.gltf");
    const json g = json::parse(jf);
    std::ifstream bf(dir + "AnimatedMorphCube.bin", std::ios::binary);
    const std::string bin((std::istreambuf_iterator<char>(bf)), std::istreambuf_iterator<char>());
    auto floats = [&](int acc) {
        const json& a = g["accessors"][acc];
        const json& v = g["bufferViews"][a["bufferView"].get<int>()];
        const size_t off = v.value("byteOffset", 0), n = a["count"].get<size_t>();
        const size_t comps = a["type"] == "VEC3" ? 3 : 1;
        std::vector<double> out(n * comps);
        for (size_t i = 0; i < out.size(); ++i) {
            float f;
            std::memcpy(&f, bin.data() + off + 4 * i, 4);
            out[i] = f;
        }
        return out;
    };
    ASSERT_EQ(g["meshes"][0]["primitives"][0]["attributes"]["POSITION"], 2);
    const auto base = floats(2), d0 = floats(4), d1 = floats(7), times = floats(10), w = floats(11);
    auto weights_at = [&](double t, double& a, double& b) {
        size_t k = 0;
        while (k + 2 < times.size() && times[k + 1] <= t) ++k;
        const double u = (t - times[k]) / (times[k + 1] - times[k]);
        a = w[2 * k] * (1 - u) + w[2 * k + 2] * u;
        b = w[2 * k + 1] * (1 - u) + w[2 * k + 3] * u;
    };
    const double t0 = 1.3, t1 = 2.5;
    const Scene s = scene_with(gltf_object(dir + "AnimatedMorphCube.gltf"), t0, t1);
    ASSERT_EQ(s.draws.size(), 1u);
    const Draw& d = s.draws[0];
    ASSERT_NE(d.mesh_close, nullptr);
    double a0, b0, a1, b1;
    weights_at(t0, a0, b0);
    weights_at(t1, a1, b1);
    EXPECT_GT(a0, 0.5);  // non-trivial blends at both ends
    EXPECT_GT(b1, 0.4);
    for (size_t v = 0; v < 24; ++v) {
        SCOPED_TRACE(v);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(d.mesh->positions[v][c], base[3 * v + c] + a0 * d0[3 * v + c] + b0 * d1[3 * v + c], 1e-9);
            EXPECT_NEAR(d.mesh_close->positions[v][c], base[3 * v + c] + a1 * d0[3 * v + c] + b1 * d1[3 * v + c],
                        1e-9);
        }
    }
    // Morphed, not skinned: the node's transform (rotation, scale 100) stays the model.
    EXPECT_FALSE(d.rigid_motion);
    EXPECT_NEAR(glm::length(glm::dvec3(d.model[0])), 100.0, 1e-4);
    // Bare file at t = 0: both weights 0, the shared undeformed mesh.
    const Scene bare = load_scene_file(dir + "AnimatedMorphCube.gltf");
    EXPECT_FALSE(bare.has_motion());
    for (size_t v = 0; v < 24; ++v) EXPECT_EQ(bare.draws[0].mesh->positions[v].y, base[3 * v + 1]);
}

TEST(GltfMorph, StaticWeightsFromMeshOrNode) {
    GltfBuild b;
    const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int t0 = b.floats({0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 3);
    const int t1 = b.floats({1, 0, 0, 0, 0, 0, 0, 0, 0}, "VEC3", 3);
    b.g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}},
                                       {"targets", {{{"POSITION", t0}}, {{"POSITION", t1}}}}}}},
                      {"weights", {0.5, 0.25}}}};
    b.g["nodes"] = {{{"mesh", 0}}, {{"mesh", 0}, {"weights", {0.0, 1.0}}}};
    b.g["scenes"] = {{{"nodes", {0, 1}}}};
    const Scene s = load_scene_file(b.write("morph"));
    ASSERT_EQ(s.draws.size(), 2u);
    expect_vec_near(s.draws[0].mesh->positions[0], {0.25, 0, 0.5}, 1e-15);  // mesh weights
    expect_vec_near(s.draws[0].mesh->positions[2], {0, 1, 0.5}, 1e-15);
    expect_vec_near(s.draws[1].mesh->positions[0], {1, 0, 0}, 1e-15);  // node weights override
    expect_vec_near(s.draws[1].mesh->positions[2], {0, 1, 0}, 1e-15);
    EXPECT_FALSE(s.has_motion());
}

TEST(GltfMorph, AnimatedWeightsChannelWithCubicSpline) {
    GltfBuild b;
    const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const int t0 = b.floats({0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 3);
    b.g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"targets", {{{"POSITION", t0}}}}}}}}};
    b.g["nodes"] = {{{"mesh", 0}}};
    // One target; keys (a, v, b) at t = 1: (99, 1, 0.5), t = 3: (-1, 4, 99): as the scalar cubic test.
    b.channel(0, "weights", {1, 3}, {99, 1, 0.5f, -1, 4, 99}, "SCALAR", 1, "CUBICSPLINE");
    const Scene s = scene_with(gltf_object(b.write("wcubic")), 1.5, 2.0);
    EXPECT_NEAR(s.draws[0].mesh->positions[1].z, 1.703125, 1e-12);
    ASSERT_NE(s.draws[0].mesh_close, nullptr);
    EXPECT_NEAR(s.draws[0].mesh_close->positions[1].z, 2.875, 1e-12);
}

// ============================================================================
// Scene JSON: shutter, camera close pose, lens, object motion
// ============================================================================
TEST(SceneMotion, ShutterDefaultsAndStaticScenes) {
    const Scene d = default_scene();
    EXPECT_EQ(d.shutter_open, 0.0);
    EXPECT_EQ(d.shutter_close, 0.0);
    EXPECT_FALSE(d.has_motion());
    EXPECT_FALSE(d.has_defocus());
    EXPECT_EQ(d.camera.view_close, d.camera.view);
    for (const auto& dr : d.draws) {
        EXPECT_EQ(dr.model_close, dr.model);
        EXPECT_FALSE(dr.moving());
    }
    const Scene o = load_scene_json_text(R"({"shutter": {"open": 2}, "objects": [{"type": "box"}]})", "", "s.json");
    EXPECT_EQ(o.shutter_open, 2.0);
    EXPECT_EQ(o.shutter_close, 2.0);
    EXPECT_EQ(o.camera.view_close, o.camera.view);  // auto-framed, still
}

TEST(SceneMotion, CameraClosePoseDefaultsToTheOpenOne) {
    const Scene s = load_scene_json_text(R"({"camera": {"position": [0, 2, 10], "target": [0, 0, 0],
        "close": {"position": [1, 2, 9]}}, "objects": [{"type": "box"}]})",
                                         "", "c.json");
    EXPECT_TRUE(s.camera.moving);
    EXPECT_EQ(s.camera.view, make_look_at({0, 2, 10}, {0, 0, 0}, {0, 1, 0}));
    EXPECT_EQ(s.camera.view_close, make_look_at({1, 2, 9}, {0, 0, 0}, {0, 1, 0}));
    EXPECT_TRUE(s.has_motion());
    EXPECT_FALSE(s.draws[0].moving());
    const Scene t = load_scene_json_text(R"({"camera": {"position": [0, 2, 10], "target": [0, 0, 0],
        "close": {"target": [1, 0, 0], "up": [0.1, 1, 0]}}, "objects": [{"type": "box"}]})",
                                         "", "c.json");
    EXPECT_EQ(t.camera.view_close, make_look_at({0, 2, 10}, {1, 0, 0}, {0.1, 1, 0}));
    const Scene same = load_scene_json_text(R"({"camera": {"position": [0, 2, 10], "target": [0, 0, 0],
        "close": {}}, "objects": [{"type": "box"}]})",
                                            "", "c.json");
    EXPECT_FALSE(same.camera.moving);
    EXPECT_FALSE(same.has_motion());
}

TEST(SceneMotion, LensFormsFocusPointAndAspect) {
    const std::string objs = R"(, "objects": [{"type": "box"}]})";
    const Scene a = load_scene_json_text(
        R"({"camera": {"position": [0, 0, 10], "target": [0, 0, 0], "lens": {"f_number": 2.0, "focal_length": 0.1,
            "focus_distance": 8}})" + objs, "", "l.json");
    EXPECT_DOUBLE_EQ(a.camera.lens.aperture_radius, 0.025);  // f / (2 N)
    EXPECT_DOUBLE_EQ(a.camera.lens.focus_distance, 8.0);
    EXPECT_DOUBLE_EQ(a.camera.lens.aspect, 1.0);
    EXPECT_TRUE(a.has_defocus());
    EXPECT_FALSE(a.has_motion());
    const Scene b = load_scene_json_text(
        R"({"camera": {"position": [0, 3, 10], "target": [0, 0, 0], "lens": {"aperture_radius": 0.2,
            "focus_point": [0, 0, 0], "aspect": 0.5}})" + objs, "", "l.json");
    EXPECT_NEAR(b.camera.lens.focus_distance, std::sqrt(109.0), 1e-12);  // the target's view depth
    EXPECT_EQ(b.camera.lens.aspect, 0.5);
    const Scene pin = load_scene_json_text(
        R"({"camera": {"position": [0, 0, 10], "target": [0, 0, 0], "lens": {"aperture_radius": 0}})" + objs, "",
        "l.json");
    EXPECT_FALSE(pin.has_defocus());
    // The lens also goes with a glTF camera.
    GltfBuild g;
    g.triangle_mesh();
    g.g["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}};
    g.g["nodes"] = {{{"mesh", 0}}, {{"camera", 0}, {"translation", {0, 0, 4}}}};
    g.g["scenes"] = {{{"nodes", {0, 1}}}};
    const Scene c = load_scene_json_text(R"({"camera": {"gltf": 0, "lens": {"aperture_radius": 0.1,
        "focus_point": [0, 0, 1]}}, "objects": [{"gltf": ")" + g.write("lenscam") + R"("}]})",
                                         "", "l.json");
    EXPECT_NEAR(c.camera.lens.focus_distance, 3.0, 1e-12);
}

TEST(SceneMotion, TransformCloseAndDeformers) {
    const Scene s = load_scene_json_text(R"({"camera": {"position": [0, 0, 10], "target": [0, 0, 0]}, "objects": [
        {"type": "box", "transform": {"translate": [1, 0, 0]}, "motion": {"transform_close": {"translate": [2, 0, 0]}}},
        {"type": "box", "size": [1, 2, 1], "motion": {"deform": {"type": "twist", "angle_deg": 90}}},
        {"type": "box", "size": [0.1, 2, 0.1], "motion": {"deform": {"type": "bend", "angle_deg": 90}}},
        {"type": "box", "motion": {"deform": {"type": "twist", "angle_deg": 0}}},
        {"type": "box", "motion": {"transform_close": {"translate": [0, 0, 0]}}}]})",
                                         "", "m.json");
    ASSERT_EQ(s.draws.size(), 5u);
    EXPECT_TRUE(s.draws[0].rigid_motion);
    EXPECT_EQ(s.draws[0].model_close, tr(2, 0, 0));
    EXPECT_EQ(s.draws[0].mesh_close, nullptr);
    // Twist 90 deg about y over y in [-1, 1]: the bottom stays, the top turns
    // by 90 deg (right-handed about +y: z -> x), the middle by 45.
    const Draw& tw = s.draws[1];
    ASSERT_NE(tw.mesh_close, nullptr);
    EXPECT_FALSE(tw.rigid_motion);
    for (size_t i = 0; i < tw.mesh->positions.size(); ++i) {
        const glm::dvec3 p = tw.mesh->positions[i], q = tw.mesh_close->positions[i];
        const double ang = 0.5 * kPi * (p.y + 1.0) / 2.0;
        expect_vec_near(q, {p.x * std::cos(ang) + p.z * std::sin(ang), p.y, -p.x * std::sin(ang) + p.z * std::cos(ang)},
                        1e-12);
    }
    // Bend 90 deg towards +x of a 2-long spine from y = -1: radius R = 2 / (pi/2),
    // centre (R, -1); a point at height s from the base and x turns by (pi/2) s / 2.
    const Draw& bd = s.draws[2];
    const double R = 2.0 / (0.5 * kPi);
    for (size_t i = 0; i < bd.mesh->positions.size(); ++i) {
        const glm::dvec3 p = bd.mesh->positions[i], q = bd.mesh_close->positions[i];
        const double phi = 0.5 * kPi * (p.y + 1.0) / 2.0;
        expect_vec_near(q, {R - (R - p.x) * std::cos(phi), -1.0 + (R - p.x) * std::sin(phi), p.z}, 1e-12);
    }
    // Lines parallel to the spine become concentric arcs: distance R - x from the centre.
    for (size_t i = 0; i < bd.mesh->positions.size(); ++i) {
        const glm::dvec3 p = bd.mesh->positions[i], q = bd.mesh_close->positions[i];
        EXPECT_NEAR(std::hypot(q.x - R, q.y + 1.0), R - p.x, 1e-12);
        if (p.y == 1.0) {
            EXPECT_NEAR(q.x, R, 1e-12);  // the top turned by the full 90 degrees
        }
    }
    // A zero deformation or an unchanged transform is not motion.
    EXPECT_FALSE(s.draws[3].moving());
    EXPECT_FALSE(s.draws[4].moving());
}

// ============================================================================
// Procedural generators for motion scenes
// ============================================================================
TEST(ProceduralMotion, LatheIsClosedOutwardAndHasPappusVolume) {
    // A cylinder r = 1, h = 2 with a cone on top (apex y = 3).
    const std::vector<glm::dvec2> prof = {{0, 0}, {1, 0}, {1, 2}, {0, 3}};
    for (int seg : {3, 8, 64}) {
        const auto m = procedural::make_lathe(prof, seg);
        EXPECT_EQ(m->triangle_count(), size_t(2 * seg * 2));
        EXPECT_TRUE(closed_and_oriented(*m));
        // Similar regular polygons: V = (S/2) sin(2 pi / S) * sum h/3 (r0^2 + r0 r1 + r1^2).
        const double k = 0.5 * seg * std::sin(2 * kPi / seg);
        EXPECT_NEAR(signed_volume(*m), k * (2.0 * 1.0 + 1.0 / 3.0), 1e-12) << seg;
    }
    EXPECT_NE(procedural::check_lathe_profile({{0.5, 0}, {1, 1}, {0, 2}}), "");
    EXPECT_NE(procedural::check_lathe_profile({{0, 0}, {0, 1}, {1, 2}, {0, 3}}), "");  // r = 0 inside
    EXPECT_THROW(procedural::make_lathe({{0, 0}, {0, 1}}, 8), std::invalid_argument);
}

TEST(ProceduralMotion, ChessPiecesAreClosedSolidsOfTheirHeight) {
    const char* names[] = {"pawn", "rook", "bishop", "queen", "king"};
    for (const char* n : names) {
        SCOPED_TRACE(n);
        procedural::ChessPiece p;
        ASSERT_TRUE(procedural::parse_chess_piece(n, p));
        const auto prof = procedural::chess_profile(p, 1.5, 8);
        EXPECT_EQ(procedural::check_lathe_profile(prof), "");
        const auto m = procedural::make_chess_piece(p, 1.5, 32, 8);
        EXPECT_TRUE(closed_and_oriented(*m));
        EXPECT_EQ(m->triangle_count(), size_t(2 * 32) * (prof.size() - 2));
        double lo = 1e9, hi = -1e9, rmax = 0;
        for (const auto& v : m->positions) {
            lo = std::min(lo, v.y);
            hi = std::max(hi, v.y);
            rmax = std::max(rmax, std::hypot(v.x, v.z));
        }
        EXPECT_NEAR(lo, 0.0, 1e-12);
        EXPECT_NEAR(hi, 1.5, 1e-12);
        EXPECT_GT(rmax, 0.2);
        EXPECT_LT(rmax, 0.65);
        // Outward faces: positive volume, equal to the polygonal Pappus sum.
        double vol = 0;
        for (size_t i = 1; i < prof.size(); ++i) {
            const double r0 = prof[i - 1].x, r1 = prof[i].x;
            vol += (prof[i].y - prof[i - 1].y) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0;
        }
        vol *= 0.5 * 32 * std::sin(2 * kPi / 32);
        EXPECT_GT(vol, 0.0);
        EXPECT_NEAR(signed_volume(*m), vol, 1e-9);
    }
    procedural::ChessPiece p;
    EXPECT_FALSE(procedural::parse_chess_piece("knight", p));
}

TEST(ProceduralMotion, SkinnedTubeWeightsPoseAndDensity) {
    procedural::SkinnedTubeParams tp;
    tp.bones = 3;
    tp.length = 3.0;
    tp.blend = 0.5;
    for (double y = 0.0; y <= 3.0; y += 0.01) {
        const auto w = procedural::skinned_tube_weights(tp, y);
        double sum = 0;
        int nonzero = 0;
        for (double x : w) sum += x, nonzero += x > 0 ? 1 : 0;
        EXPECT_NEAR(sum, 1.0, 1e-15);
        EXPECT_LE(nonzero, 2);
    }
    EXPECT_EQ(procedural::skinned_tube_weights(tp, 0.2), (std::vector<double>{1, 0, 0}));   // inside bone 0
    EXPECT_EQ(procedural::skinned_tube_weights(tp, 1.5), (std::vector<double>{0, 1, 0}));   // middle of bone 1
    EXPECT_EQ(procedural::skinned_tube_weights(tp, 2.9), (std::vector<double>{0, 0, 1}));   // tip
    const auto mid = procedural::skinned_tube_weights(tp, 1.0);                              // on joint 1
    EXPECT_NEAR(mid[0], 0.5, 1e-15);
    EXPECT_NEAR(mid[1], 0.5, 1e-15);
    const auto rest = procedural::make_skinned_tube_rest(tp);
    EXPECT_TRUE(closed_and_oriented(*rest));
    EXPECT_GT(signed_volume(*rest), 0.0);
    // Zero pose = rest; a bend of the last joint only moves vertices past joint 2,
    // rigidly about (0, 2, 0) where the weight is 1.
    const auto zero = procedural::pose_skinned_tube(tp, *rest, {0, 0, 0});
    for (size_t i = 0; i < rest->positions.size(); ++i) expect_vec_near(zero->positions[i], rest->positions[i], 1e-15);
    const auto bent = procedural::pose_skinned_tube(tp, *rest, {0, 0, 90});
    for (size_t i = 0; i < rest->positions.size(); ++i) {
        const glm::dvec3 p = rest->positions[i];
        if (p.y < 2.0 - 0.25 - 1e-9) expect_vec_near(bent->positions[i], p, 1e-15);
        if (p.y > 2.0 + 0.25 + 1e-9) {
            expect_vec_near(bent->positions[i], {-(p.y - 2.0), 2.0 + p.x, p.z}, 1e-12);  // Rz(90) about (0,2,0)
        }
    }
    // Chained joints: the first joint turns everything above it too.
    const auto M = procedural::skinned_tube_bones(tp, {90, 0, 0});
    expect_vec_near(xf(M[2], {0, 3, 0}), {-3, 0, 0}, 1e-12);
    // The dense option of the papers' hard case.
    tp.segments = 256;
    tp.rings = 191;
    const auto t0 = std::chrono::steady_clock::now();
    const auto dense = procedural::make_skinned_tube_rest(tp);
    const auto posed = procedural::pose_skinned_tube(tp, *dense, {10, 20, 30});
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(dense->triangle_count(), 98304u);
    EXPECT_EQ(posed->indices, dense->indices);
    EXPECT_LT(sec, 0.5);
}

TEST(ProceduralMotion, SphereFieldMotionDistribution) {
    procedural::SphereFieldParams p;
    p.count = 4000;
    p.seed = 9;
    const auto still = procedural::make_sphere_field(p, RenderState{}, "f");
    p.motion.enabled = true;
    p.motion.speed_min = 0.5;
    p.motion.speed_max = 2.0;
    p.motion.static_fraction = 0.25;
    p.motion.seed = 4;
    const auto moving = procedural::make_sphere_field(p, RenderState{}, "f");
    ASSERT_EQ(moving.size(), still.size());
    size_t n_static = 0;
    double lo = 1e9, hi = 0, sum_dir = 0;
    for (size_t i = 0; i < moving.size(); ++i) {
        EXPECT_EQ(moving[i].model, still[i].model);  // open positions do not depend on motion
        const glm::dvec3 d = glm::dvec3(moving[i].model_close[3] - moving[i].model[3]);
        EXPECT_EQ(glm::dvec3(moving[i].model_close[0]), glm::dvec3(moving[i].model[0]));  // same radius
        if (!moving[i].rigid_motion) {
            ++n_static;
            EXPECT_EQ(glm::length(d), 0.0);
            continue;
        }
        lo = std::min(lo, glm::length(d));
        hi = std::max(hi, glm::length(d));
        sum_dir += d.y / glm::length(d);
    }
    // 25% +- 4 sigma of a binomial(4000, 0.25)
    EXPECT_NEAR(double(n_static), 1000.0, 4 * std::sqrt(4000 * 0.25 * 0.75));
    EXPECT_GE(lo, 0.5 - 1e-12);
    EXPECT_LE(hi, 2.0 + 1e-12);
    EXPECT_LT(lo, 0.55);
    EXPECT_GT(hi, 1.95);
    EXPECT_NEAR(sum_dir / double(moving.size() - n_static), 0.0, 0.05);  // isotropic: mean dy ~ 0
    p.motion.planar = true;
    for (const auto& d : procedural::make_sphere_field(p, RenderState{}, "f"))
        EXPECT_EQ(d.model_close[3].y, d.model[3].y);
}

// ============================================================================
// The motion / defocus scenes in scenes/
// ============================================================================
namespace {

struct Metrics {
    double max_motion_px = 0.0;  // screen displacement of visible vertices over the shutter
    double min_coc_px = 1e300, max_coc_px = 0.0;  // thin-lens CoC radius at shutter open
    double visible = 0.0;        // fraction of vertices in the frustum at open
    size_t moving_draws = 0;
};

Metrics metrics(const Scene& s) {
    Metrics m;
    const double px_per_ndc_y = 0.5 * s.height;
    const double focal_px = px_per_ndc_y / std::tan(0.5 * s.camera.yfov_rad);
    size_t in = 0, n = 0;
    for (const auto& d : s.draws) {
        if (d.moving()) ++m.moving_draws;
        const Mesh& close = d.mesh_close ? *d.mesh_close : *d.mesh;
        const glm::dmat4 A = s.camera.proj * s.camera.view * d.model;
        const glm::dmat4 B = s.camera.proj * s.camera.view_close * d.model_close;
        for (size_t i = 0; i < d.mesh->positions.size(); ++i) {
            const glm::dvec4 c0 = A * glm::dvec4(d.mesh->positions[i], 1.0);
            const glm::dvec4 c1 = B * glm::dvec4(close.positions[i], 1.0);
            ++n;
            if (!(c0.w > 0 && c0.z >= 0 && c0.z <= c0.w && std::fabs(c0.x) <= c0.w && std::fabs(c0.y) <= c0.w))
                continue;
            ++in;
            if (c1.w > 0) {
                const double dx = (c1.x / c1.w - c0.x / c0.w) * 0.5 * s.width;
                const double dy = (c1.y / c1.w - c0.y / c0.w) * 0.5 * s.height;
                m.max_motion_px = std::max(m.max_motion_px, std::hypot(dx, dy));
            }
            if (s.has_defocus()) {
                // Thin lens: radius A |1/F - 1/d| in view-plane units at distance 1.
                const double coc = s.camera.lens.aperture_radius *
                                   std::fabs(1.0 / s.camera.lens.focus_distance - 1.0 / c0.w) * focal_px;
                m.min_coc_px = std::min(m.min_coc_px, coc);
                m.max_coc_px = std::max(m.max_coc_px, coc);
            }
        }
    }
    m.visible = n ? double(in) / double(n) : 0.0;
    return m;
}

}  // namespace

TEST(SceneFilesMotion, EachSceneHasItsEffects) {
    struct Case {
        const char* file;
        size_t triangles;
        bool motion, defocus;
        double motion_lo, motion_hi;  // max screen motion, pixels
        double coc_hi_lo, coc_hi_hi;  // max CoC radius, pixels
    };
    const Case cases[] = {
        {"chess_motion.json", 12768, true, false, 30, 100, 0, 0},
        {"chess_defocus.json", 12768, false, true, 0, 0, 5, 15},
        {"chess_motion_defocus.json", 12768, true, true, 30, 100, 5, 15},
        {"spheres_motion.json", 84608, true, false, 50, 150, 0, 0},
        {"camera_motion.json", 32768, true, false, 20, 120, 0, 0},
        {"skinned_motion.json", 98336, true, false, 50, 200, 0, 0},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.file);
        const auto t0 = std::chrono::steady_clock::now();
        const Scene s = load_scene_file(kScenes + c.file);
        const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_LT(sec, 1.0);
        EXPECT_EQ(s.triangle_count(), c.triangles);
        EXPECT_EQ(s.has_motion(), c.motion);
        EXPECT_EQ(s.has_defocus(), c.defocus);
        EXPECT_LE(s.width, 960);
        EXPECT_LE(s.height, 540);
        const Metrics m = metrics(s);
        EXPECT_GT(m.visible, 0.6);
        if (c.motion) {
            EXPECT_GE(m.max_motion_px, c.motion_lo);
            EXPECT_LE(m.max_motion_px, c.motion_hi);
        } else {
            EXPECT_EQ(m.max_motion_px, 0.0);
        }
        if (c.defocus) {
            EXPECT_LT(m.min_coc_px, 0.5);  // something is in focus
            EXPECT_GE(m.max_coc_px, c.coc_hi_lo);
            EXPECT_LE(m.max_coc_px, c.coc_hi_hi);
        }
        for (const auto& d : s.draws) {
            ASSERT_TRUE(d.mesh);
            if (d.mesh_close) {
                EXPECT_EQ(d.mesh_close->indices, d.mesh->indices);
                EXPECT_EQ(d.mesh_close->positions.size(), d.mesh->positions.size());
            }
            EXPECT_EQ(d.rigid_motion, d.model_close != d.model);
        }
    }
}

TEST(SceneFilesMotion, SceneSpecifics) {
    // chess: the defocus scene is the motion scene at shutter open.
    const Scene m = load_scene_file(kScenes + "chess_motion.json");
    const Scene d = load_scene_file(kScenes + "chess_defocus.json");
    const Scene md = load_scene_file(kScenes + "chess_motion_defocus.json");
    ASSERT_EQ(m.draws.size(), d.draws.size());
    size_t moving = 0;
    for (size_t i = 0; i < m.draws.size(); ++i) {
        EXPECT_EQ(m.draws[i].model, d.draws[i].model);
        EXPECT_EQ(m.draws[i].mesh->positions, d.draws[i].mesh->positions);
        EXPECT_EQ(md.draws[i].model_close, m.draws[i].model_close);
        moving += m.draws[i].rigid_motion;
    }
    EXPECT_EQ(moving, 6u);
    EXPECT_EQ(m.draws[0].mesh->triangle_count(), 32u);  // 4x4-quad board
    EXPECT_DOUBLE_EQ(d.camera.lens.aperture_radius, 0.2);  // f / (2 N) = 0.8 / 4
    EXPECT_EQ(d.camera.lens.focus_distance, md.camera.lens.focus_distance);
    // spheres: some still, some moving.
    const Scene sp = load_scene_file(kScenes + "spheres_motion.json");
    const Metrics ms = metrics(sp);
    EXPECT_GT(ms.moving_draws, 80u);
    EXPECT_LT(ms.moving_draws, 150u);
    // camera: only the camera moves.
    const Scene cm = load_scene_file(kScenes + "camera_motion.json");
    EXPECT_TRUE(cm.camera.moving);
    EXPECT_EQ(metrics(cm).moving_draws, 0u);
    // skinned: per-vertex motion on the dense mesh.
    const Scene sk = load_scene_file(kScenes + "skinned_motion.json");
    ASSERT_EQ(sk.draws.size(), 2u);
    EXPECT_NE(sk.draws[1].mesh_close, nullptr);
    EXPECT_FALSE(sk.draws[1].rigid_motion);
    EXPECT_EQ(sk.draws[1].mesh->triangle_count(), 98304u);
}
