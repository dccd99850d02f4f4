// Scene loaders: camera math, procedural generators, scene JSON, glTF 2.0
// (features and validation), the shipped scenes and the real Khronos samples
// of Debian's assimp-testmodels (skipped when not installed).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "rtl_models/errors.h"
#include "testbench/unit/loader_test_util.h"
#include "rtl_models/gltf_loader.h"
#include "rtl_models/procedural.h"
#include "rtl_models/scene.h"

using namespace stochz;
using nlohmann::json;

namespace {

using namespace loader_test;

const std::string kBad = kSrc + "/testbench/data/bad/";

std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

glm::dvec3 tri_normal(const Mesh& m, size_t t) {
    const glm::dvec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                     c = m.positions[m.indices[3 * t + 2]];
    return glm::cross(b - a, c - a);
}

glm::dvec3 tri_centroid(const Mesh& m, size_t t) {
    return (m.positions[m.indices[3 * t]] + m.positions[m.indices[3 * t + 1]] + m.positions[m.indices[3 * t + 2]]) /
           3.0;
}

void expect_valid_mesh(const Mesh& m) {
    ASSERT_EQ(m.indices.size() % 3, 0u);
    for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
    for (const auto& p : m.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
}

bool inside_frustum(const glm::dvec4& c) {
    return c.w > 0 && c.z >= 0 && c.z <= c.w && std::fabs(c.x) <= c.w && std::fabs(c.y) <= c.w;
}

// Fraction of (sampled) triangle vertices inside the view frustum.
double visible_vertex_fraction(const Scene& s) {
    size_t in = 0, n = 0;
    for (const auto& d : s.draws) {
        const glm::dmat4 mvp = s.camera.proj * s.camera.view * d.model;
        const size_t step = std::max<size_t>(1, d.mesh->indices.size() / 2000);
        for (size_t k = 0; k < d.mesh->indices.size(); k += step) {
            ++n;
            if (inside_frustum(mvp * glm::dvec4(d.mesh->positions[d.mesh->indices[k]], 1.0))) ++in;
        }
    }
    return n ? double(in) / double(n) : 0.0;
}

// ---- building small glTF files in a temp dir --------------------------------

template <class T>
void append_pod(std::string& buf, std::initializer_list<T> vals) {
    for (T v : vals) buf.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

std::string write_temp(const std::string& name, const std::string& text) {
    return write_temp_file("stochz_scene", name, text);
}

// A glTF with one buffer (data URI) holding `buf`; caller fills the rest.
json gltf_with_buffer(const std::string& buf) {
    json g;
    g["asset"] = {{"version", "2.0"}};
    g["buffers"] = json::array(
        {{{"byteLength", buf.size()}, {"uri", "data:application/octet-stream;base64," + base64(buf)}}});
    return g;
}

Scene load_gltf_json(const std::string& name, const json& g) {
    return load_scene_file(write_temp(name + ".gltf", g.dump()));
}

// Unit square quad in z = 0 (CCW seen from +z): 0(0,0) 1(1,0) 2(1,1) 3(0,1).
std::string quad_positions() {
    std::string b;
    append_pod<float>(b, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
    return b;
}

}  // namespace

// ============================================================================
// Camera math
// ============================================================================
TEST(SceneCamera, PerspectiveMapsNearToZeroFarToOne) {
    const double n = 0.5, f = 40.0;
    const glm::dmat4 P = make_perspective_d3d(glm::radians(60.0), 16.0 / 9.0, n, f);
    const glm::dvec4 cn = P * glm::dvec4(0.3, -0.2, -n, 1.0);
    const glm::dvec4 cf = P * glm::dvec4(3.0, 2.0, -f, 1.0);
    EXPECT_DOUBLE_EQ(cn.w, n);  // w = -z_view
    EXPECT_DOUBLE_EQ(cf.w, f);
    EXPECT_NEAR(cn.z / cn.w, 0.0, 1e-15);
    EXPECT_NEAR(cf.z / cf.w, 1.0, 1e-15);
    // Monotonic in between, and outside [0,1] beyond the planes.
    double prev = -1;
    for (double z = n; z <= f; z *= 1.5) {
        const glm::dvec4 c = P * glm::dvec4(0, 0, -z, 1);
        EXPECT_GT(c.z / c.w, prev);
        prev = c.z / c.w;
    }
    const glm::dvec4 before = P * glm::dvec4(0, 0, -0.9 * n, 1), after = P * glm::dvec4(0, 0, -1.1 * f, 1);
    EXPECT_LT(before.z / before.w, 0.0);
    EXPECT_GT(after.z / after.w, 1.0);
}

TEST(SceneCamera, PerspectiveFieldOfViewAndAspect) {
    const double fov = glm::radians(45.0), aspect = 2.0;
    const glm::dmat4 P = make_perspective_d3d(fov, aspect, 0.1, 100.0);
    const double z = -10.0, top = -z * std::tan(fov / 2), right = top * aspect;
    const glm::dvec4 t = P * glm::dvec4(0, top, z, 1), r = P * glm::dvec4(right, 0, z, 1);
    EXPECT_NEAR(t.y / t.w, 1.0, 1e-12);
    EXPECT_NEAR(r.x / r.w, 1.0, 1e-12);
}

TEST(SceneCamera, InfiniteFarPlane) {
    const double n = 0.25;
    const glm::dmat4 P = make_perspective_d3d(glm::radians(50.0), 1.5, n, 0.0);
    const glm::dvec4 cn = P * glm::dvec4(0, 0, -n, 1);
    EXPECT_NEAR(cn.z / cn.w, 0.0, 1e-15);
    double prev = 0.0;
    for (double z : {1.0, 10.0, 1e3, 1e6, 1e9}) {
        const glm::dvec4 c = P * glm::dvec4(0, 0, -z, 1);
        const double d = c.z / c.w;
        EXPECT_GT(d, prev);
        EXPECT_LT(d, 1.0);
        EXPECT_NEAR(d, 1.0 - n / z, 1e-12);
        prev = d;
    }
}

TEST(SceneCamera, PerspectiveRejectsBadParameters) {
    EXPECT_THROW(make_perspective_d3d(0.0, 1.0, 0.1, 10.0), std::invalid_argument);
    EXPECT_THROW(make_perspective_d3d(1.0, 0.0, 0.1, 10.0), std::invalid_argument);
    EXPECT_THROW(make_perspective_d3d(1.0, 1.0, 0.0, 10.0), std::invalid_argument);
    EXPECT_THROW(make_perspective_d3d(1.0, 1.0, 1.0, 0.5), std::invalid_argument);
}

TEST(SceneCamera, LookAtIsRightHandedLookingDownMinusZ) {
    const glm::dvec3 eye(1, 2, 3), target(4, 2, -1);
    const glm::dmat4 V = make_look_at(eye, target, glm::dvec3(0, 1, 0));
    const glm::dvec4 e = V * glm::dvec4(eye, 1), t = V * glm::dvec4(target, 1);
    EXPECT_NEAR(glm::length(glm::dvec3(e)), 0.0, 1e-12);
    EXPECT_NEAR(t.x, 0.0, 1e-12);
    EXPECT_NEAR(t.y, 0.0, 1e-12);
    EXPECT_NEAR(t.z, -5.0, 1e-12);
    const glm::dvec4 up = V * glm::dvec4(eye + glm::dvec3(0, 1, 0), 1);
    EXPECT_GT(up.y, 0.99);
    EXPECT_THROW(make_look_at(eye, eye, glm::dvec3(0, 1, 0)), std::invalid_argument);
    EXPECT_THROW(make_look_at(eye, eye + glm::dvec3(0, 2, 0), glm::dvec3(0, 1, 0)), std::invalid_argument);
}

// ============================================================================
// Procedural generators
// ============================================================================
TEST(SceneProcedural, PlaneCountsAndFacesUp) {
    auto m = procedural::make_plane(4.0, 2.0, 8, 3);
    expect_valid_mesh(*m);
    EXPECT_EQ(m->triangle_count(), 2u * 8 * 3);
    EXPECT_EQ(m->positions.size(), 9u * 4);
    for (size_t t = 0; t < m->triangle_count(); ++t) {
        const glm::dvec3 nrm = tri_normal(*m, t);
        EXPECT_GT(nrm.y, 0.0);
        EXPECT_NEAR(nrm.x, 0.0, 1e-12);
    }
    glm::dvec3 lo(1e9), hi(-1e9);
    for (auto& p : m->positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    EXPECT_EQ(lo, glm::dvec3(-2, 0, -1));
    EXPECT_EQ(hi, glm::dvec3(2, 0, 1));
}

TEST(SceneProcedural, BoxIsClosedAndOutwardFacing) {
    auto m = procedural::make_box(glm::dvec3(1, 2, 3));
    expect_valid_mesh(*m);
    EXPECT_EQ(m->triangle_count(), 12u);
    double area = 0;
    for (size_t t = 0; t < 12; ++t) {
        EXPECT_GT(glm::dot(tri_normal(*m, t), tri_centroid(*m, t)), 0.0) << "triangle " << t;
        area += 0.5 * glm::length(tri_normal(*m, t));
    }
    EXPECT_NEAR(area, 2 * (1 * 2 + 2 * 3 + 1 * 3), 1e-12);
}

TEST(SceneProcedural, SphereCountsAndOutwardFacing) {
    for (auto sr : {std::pair<int, int>{3, 2}, {8, 4}, {32, 16}}) {
        auto m = procedural::make_sphere(2.0, sr.first, sr.second);
        expect_valid_mesh(*m);
        EXPECT_EQ(m->triangle_count(), size_t(2 * sr.first * (sr.second - 1)));
        for (size_t t = 0; t < m->triangle_count(); ++t)
            EXPECT_GT(glm::dot(tri_normal(*m, t), tri_centroid(*m, t)), 0.0) << "triangle " << t;
        for (auto& p : m->positions) EXPECT_NEAR(glm::length(p), 2.0, 1e-12);
    }
    EXPECT_THROW(procedural::make_sphere(1.0, 2, 4), std::invalid_argument);
    EXPECT_THROW(procedural::make_sphere(0.0, 8, 4), std::invalid_argument);
}

TEST(SceneProcedural, TerrainIsDeterministicAndSeeded) {
    procedural::TerrainParams p;
    p.nx = 40;
    p.nz = 30;
    p.size_x = 80;
    p.size_z = 60;
    p.amplitude = 6;
    p.seed = 11;
    auto a = procedural::make_terrain(p), b = procedural::make_terrain(p);
    expect_valid_mesh(*a);
    EXPECT_EQ(a->triangle_count(), 2u * 40 * 30);
    EXPECT_EQ(a->positions, b->positions);
    EXPECT_EQ(a->indices, b->indices);
    double lo = 1e9, hi = -1e9;
    for (auto& v : a->positions) lo = std::min(lo, v.y), hi = std::max(hi, v.y);
    EXPECT_LE(hi, 6.0 + 1e-9);
    EXPECT_GE(lo, -6.0 - 1e-9);
    EXPECT_GT(hi - lo, 2.0);  // not flat
    for (size_t t = 0; t < a->triangle_count(); ++t) EXPECT_GT(tri_normal(*a, t).y, 0.0);
    EXPECT_DOUBLE_EQ(procedural::terrain_height(p, a->positions[57].x, a->positions[57].z), a->positions[57].y);
    p.seed = 12;
    auto c = procedural::make_terrain(p);
    EXPECT_NE(a->positions, c->positions);
}

TEST(SceneProcedural, SphereFieldSharesOneMeshAndStaysInRegion) {
    procedural::SphereFieldParams p;
    p.count = 50;
    p.seed = 5;
    p.region_min = glm::dvec3(-5, 1, -5);
    p.region_max = glm::dvec3(5, 2, 5);
    p.radius_min = 0.2;
    p.radius_max = 0.4;
    RenderState st;
    st.compare = CompareFunc::LessEqual;
    auto d = procedural::make_sphere_field(p, st, "f");
    ASSERT_EQ(d.size(), 50u);
    auto d2 = procedural::make_sphere_field(p, st, "f");
    for (size_t i = 0; i < d.size(); ++i) {
        EXPECT_EQ(d[i].mesh, d[0].mesh);
        EXPECT_EQ(d[i].state.compare, CompareFunc::LessEqual);
        EXPECT_EQ(d[i].model, d2[i].model);
        const glm::dvec3 c(d[i].model[3]);
        EXPECT_TRUE(glm::all(glm::greaterThanEqual(c, p.region_min)) && glm::all(glm::lessThanEqual(c, p.region_max)));
        EXPECT_GE(d[i].model[0][0], 0.2);
        EXPECT_LE(d[i].model[0][0], 0.4);
    }
    EXPECT_EQ(d[7].name, "f[7]");
}

TEST(SceneProcedural, TerrainOf200kTrianglesIsFast) {
    procedural::TerrainParams p;
    p.nx = p.nz = 320;
    const auto t0 = std::chrono::steady_clock::now();
    auto m = procedural::make_terrain(p);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(m->triangle_count(), 204800u);
    EXPECT_LT(s, 0.5);
}

// ============================================================================
// Default scene and shipped scene files
// ============================================================================
TEST(SceneFiles, DefaultSceneMatchesFileAndIsSmall) {
    const Scene s = default_scene();
    EXPECT_EQ(s.width, 320);
    EXPECT_EQ(s.height, 180);
    EXPECT_EQ(s.source, "<embedded>");
    EXPECT_GE(s.triangle_count(), 2000u);
    EXPECT_LE(s.triangle_count(), 5000u);
    EXPECT_GT(visible_vertex_fraction(s), 0.5);
    // Camera looks slightly down.
    const glm::dmat4 inv = glm::inverse(s.camera.view);
    const glm::dvec3 fwd = -glm::dvec3(inv[2]);
    EXPECT_LT(fwd.y, -0.05);
    EXPECT_GT(fwd.y, -0.6);
    EXPECT_EQ(slurp(kScenes + "default.json"), std::string(default_scene_json()));
    const Scene f = load_scene_file(kScenes + "default.json");
    EXPECT_EQ(f.triangle_count(), s.triangle_count());
    EXPECT_EQ(f.camera.proj, s.camera.proj);
}

TEST(SceneFiles, LargeTerrain) {
    const auto t0 = std::chrono::steady_clock::now();
    const Scene s = load_scene_file(kScenes + "large_terrain.json");
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(s.width, 1920);
    EXPECT_EQ(s.height, 1080);
    EXPECT_GE(s.triangle_count(), 200000u);
    EXPECT_GT(visible_vertex_fraction(s), 0.3);
    EXPECT_LT(sec, 0.5);
}

TEST(SceneFiles, EngineAndClearCoat) {
    SKIP_IF_NO_ASSETS();
    const Scene e = load_scene_file(kScenes + "engine.json");
    EXPECT_EQ(e.triangle_count(), 121496u);
    EXPECT_EQ(e.draws.size(), 115u);
    EXPECT_GT(visible_vertex_fraction(e), 0.99);  // the whole engine is in view
    const Scene c = load_scene_file(kScenes + "clearcoat.json");
    EXPECT_EQ(c.triangle_count(), 37116u);
    EXPECT_GT(visible_vertex_fraction(c), 0.99);
}

// ============================================================================
// Scene JSON
// ============================================================================
TEST(SceneJson, TransformStateAndNames) {
    const Scene s = load_scene_json_text(R"({
        "width": 100, "height": 50,
        "camera": {"position": [0, 0, 10], "target": [0, 0, 0], "yfov_deg": 60, "znear": 1, "zfar": 0},
        "objects": [
          {"type": "box", "name": "b", "transform": {"translate": [1, 2, 3], "rotate_deg": [0, 90, 0], "scale": [2, 3, 4]},
           "state": {"compare": "greater_equal", "cull": "front", "depth_write": false}},
          {"type": "grid", "size": [2, 4], "subdivisions": [3, 5], "transform": {"rotate_axis_angle": [1, 0, 0, 90], "scale": 2}},
          {"type": "sphere", "transform": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1]}}
        ]})",
                                         "", "t.json");
    ASSERT_EQ(s.draws.size(), 3u);
    EXPECT_EQ(s.name, "t");
    EXPECT_EQ(s.width, 100);
    EXPECT_EQ(s.camera.zfar, 0.0);
    EXPECT_EQ(s.camera.znear, 1.0);
    const Draw& b = s.draws[0];
    EXPECT_EQ(b.name, "b");
    EXPECT_EQ(b.state.compare, CompareFunc::GreaterEqual);
    EXPECT_EQ(b.state.cull, CullMode::Front);
    EXPECT_FALSE(b.state.depth_write);
    // T * Ry(90) * S applied to x-axis point (1,0,0): S -> (2,0,0), Ry(90) -> (0,0,-2), T -> (1,2,1)
    const glm::dvec4 p = b.model * glm::dvec4(1, 0, 0, 1);
    EXPECT_NEAR(p.x, 1, 1e-12);
    EXPECT_NEAR(p.y, 2, 1e-12);
    EXPECT_NEAR(p.z, 1, 1e-12);
    EXPECT_EQ(s.draws[1].name, "objects[1]:grid");
    EXPECT_EQ(s.draws[1].mesh->triangle_count(), 30u);
    EXPECT_EQ(s.draws[1].state.cull, CullMode::Back);  // defaults
    EXPECT_EQ(s.draws[1].state.compare, CompareFunc::Less);
    EXPECT_TRUE(s.draws[1].state.depth_write);
    const glm::dvec4 q = s.draws[1].model * glm::dvec4(0, 1, 0, 1);  // Rx(90): y -> z, then scale 2
    EXPECT_NEAR(q.z, 2, 1e-12);
    EXPECT_EQ(glm::dvec3(s.draws[2].model[3]), glm::dvec3(5, 6, 7));
}

TEST(SceneJson, RotateDegOrderIsXThenYThenZ) {
    const Scene s = load_scene_json_text(
        R"({"camera": {"position": [0,0,10], "target": [0,0,0]},
            "objects": [{"type": "box", "transform": {"rotate_deg": [90, 90, 0]}}]})",
        "", "r.json");
    // Rx(90) takes +y to +z, then Ry(90) takes +z to +x.
    const glm::dvec4 v = s.draws[0].model * glm::dvec4(0, 1, 0, 0);
    EXPECT_NEAR(v.x, 1, 1e-12);
    EXPECT_NEAR(v.y, 0, 1e-12);
    EXPECT_NEAR(v.z, 0, 1e-12);
}

TEST(SceneJson, AutoFrameKeepsEverythingInView) {
    const Scene s = load_scene_json_text(R"({"width": 200, "height": 100, "objects": [
        {"type": "box", "size": [10, 1, 1], "transform": {"translate": [50, 0, 0]}},
        {"type": "sphere", "radius": 3, "transform": {"translate": [30, 5, -7]}}]})",
                                         "", "auto.json");
    EXPECT_DOUBLE_EQ(visible_vertex_fraction(s), 1.0);
    EXPECT_GT(s.camera.znear, 0.0);
    EXPECT_GT(s.camera.zfar, s.camera.znear);
    const Scene t = load_scene_json_text(R"({"width": 100, "height": 300, "objects": [{"type": "plane", "size": 40}]})",
                                         "", "tall.json");
    EXPECT_DOUBLE_EQ(visible_vertex_fraction(t), 1.0);
}

TEST(SceneJson, UnknownKeysNameThePath) {
    expect_input_error([] { load_scene_file(kBad + "scene_unknown_key.json"); },
                       {"scene_unknown_key.json", "objects[2].trnasform", "unknown key"});
    expect_input_error([] { load_scene_json_text(R"({"objects": [], "camera": {"gltf": 0, "fov": 1}})", "", "k.json"); },
                       {"k.json: camera.fov: unknown key"});
    expect_input_error(
        [] { load_scene_json_text(R"({"objects": [{"type": "box", "state": {"cmp": "less"}}]})", "", "k.json"); },
        {"k.json: objects[0].state.cmp: unknown key"});
}

TEST(SceneJson, GltfObjectsRelativePathsAndCullOverride) {
    SKIP_IF_NO_ASSETS();
    const std::string text = R"({"camera": {"position": [0,0,5], "target": [0,0,0]}, "objects": [
        {"gltf": "Mesh_PrimitiveMode_13.gltf", "name": "q"},
        {"gltf": "Mesh_PrimitiveMode_13.gltf", "state": {"cull": "front", "compare": "always"},
         "transform": {"translate": [3, 0, 0]}}]})";
    const Scene s = load_scene_json_text(text, kAssimp + "glTF-Asset-Generator/Mesh_PrimitiveMode", "rel.json");
    ASSERT_EQ(s.draws.size(), 2u);
    EXPECT_EQ(s.draws[0].state.cull, CullMode::Back);  // material not doubleSided
    EXPECT_EQ(s.draws[1].state.cull, CullMode::Front);
    EXPECT_EQ(s.draws[1].state.compare, CompareFunc::Always);
    EXPECT_NEAR(s.draws[1].model[3].x - s.draws[0].model[3].x, 3.0, 1e-12);
    EXPECT_EQ(s.draws[0].name.rfind("q/", 0), 0u);
}

// ============================================================================
// glTF features (generated files)
// ============================================================================
TEST(SceneGltf, StripFanAndNonIndexed) {
    std::string buf = quad_positions();
    const size_t idx_off = buf.size();
    append_pod<uint16_t>(buf, {0, 1, 3, 2});  // strip: (0,1,3), (1,2,3) after winding fix-up
    append_pod<uint16_t>(buf, {0, 1, 2, 3});  // fan: (1,2,0), (2,3,0)
    json g = gltf_with_buffer(buf);
    g["bufferViews"] = {{{"buffer", 0}, {"byteLength", 48}},
                        {{"buffer", 0}, {"byteOffset", idx_off}, {"byteLength", 8}},
                        {{"buffer", 0}, {"byteOffset", idx_off + 8}, {"byteLength", 8}}};
    g["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                      {{"bufferView", 1}, {"componentType", 5123}, {"count", 4}, {"type", "SCALAR"}},
                      {{"bufferView", 2}, {"componentType", 5123}, {"count", 4}, {"type", "SCALAR"}},
                      {{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}};
    g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 5}},
                                    {{"attributes", {{"POSITION", 0}}}, {"indices", 2}, {"mode", 6}},
                                    {{"attributes", {{"POSITION", 3}}}},                       // non-indexed list
                                    {{"attributes", {{"POSITION", 0}}}, {"mode", 1}},          // lines: skipped
                                    {{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}};      // points: skipped
    g["nodes"] = {{{"mesh", 0}}};
    g["scenes"] = {{{"nodes", {0}}}};
    const Scene s = load_gltf_json("strip", g);
    ASSERT_EQ(s.draws.size(), 3u);
    const Mesh& strip = *s.draws[0].mesh;
    EXPECT_EQ(strip.indices, (std::vector<uint32_t>{0, 1, 3, 1, 2, 3}));
    const Mesh& fan = *s.draws[1].mesh;
    EXPECT_EQ(fan.indices, (std::vector<uint32_t>{1, 2, 0, 2, 3, 0}));
    EXPECT_EQ(s.draws[2].mesh->indices, (std::vector<uint32_t>{0, 1, 2}));
    for (int k = 0; k < 3; ++k)
        for (size_t t = 0; t < s.draws[k].mesh->triangle_count(); ++t)
            EXPECT_GT(tri_normal(*s.draws[k].mesh, t).z, 0.0) << "draw " << k << " tri " << t;
    EXPECT_EQ(s.triangle_count(), 5u);
}

TEST(SceneGltf, TrsInstancingDoubleSidedAndCamera) {
    std::string buf = quad_positions();
    json g = gltf_with_buffer(buf);
    g["bufferViews"] = {{{"buffer", 0}, {"byteLength", 48}, {"byteStride", 12}}};
    g["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}};
    g["materials"] = {{{"doubleSided", true}}, {{"name", "single"}}};
    g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"material", 0}},
                                    {{"attributes", {{"POSITION", 0}}}, {"material", 1}}}}}};
    const double s2 = std::sqrt(0.5);
    g["nodes"] = {{{"children", {1, 2}}, {"translation", {10, 0, 0}}},
                  {{"mesh", 0}, {"rotation", {0, 0, s2, s2}}, {"scale", {2, 2, 2}}, {"name", "inst_a"}},
                  {{"mesh", 0}, {"translation", {0, 5, 0}}},
                  {{"camera", 0}, {"translation", {0, 0, 20}}}};
    g["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.6}, {"znear", 0.5}, {"zfar", 50}}}}};
    g["scenes"] = {{{"nodes", {0, 3}}}};
    const Scene s = load_gltf_json("trs", g);
    ASSERT_EQ(s.draws.size(), 4u);
    // Same primitive instanced under two nodes: the Mesh is shared.
    EXPECT_EQ(s.draws[0].mesh, s.draws[2].mesh);
    EXPECT_EQ(s.draws[1].mesh, s.draws[3].mesh);
    EXPECT_NE(s.draws[0].mesh, s.draws[1].mesh);
    EXPECT_EQ(s.draws[0].state.cull, CullMode::None);
    EXPECT_EQ(s.draws[1].state.cull, CullMode::Back);
    // T(10,0,0) * [R(90 deg about z) * S(2)] applied to (1,0,0) -> (10, 2, 0)
    const glm::dvec4 p = s.draws[0].model * glm::dvec4(1, 0, 0, 1);
    EXPECT_NEAR(p.x, 10, 1e-12);
    EXPECT_NEAR(p.y, 2, 1e-12);
    EXPECT_NEAR(p.z, 0, 1e-12);
    EXPECT_EQ(glm::dvec3(s.draws[2].model[3]), glm::dvec3(10, 5, 0));
    EXPECT_NE(s.draws[0].name.find("inst_a"), std::string::npos);
    // Camera: no aspectRatio -> 800x600 frame, view = inverse(translate(0,0,20)).
    EXPECT_EQ(s.width, 800);
    EXPECT_EQ(s.height, 600);
    const glm::dvec4 o = s.camera.view * glm::dvec4(0, 0, 0, 1);
    EXPECT_NEAR(o.z, -20, 1e-12);
    EXPECT_EQ(s.camera.proj, make_perspective_d3d(0.6, 800.0 / 600.0, 0.5, 50));
}

TEST(SceneGltf, NoSceneUsesRootNodes) {
    json g = gltf_with_buffer(quad_positions());
    g["bufferViews"] = {{{"buffer", 0}, {"byteLength", 48}}};
    g["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}};
    g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}};
    g["nodes"] = {{{"mesh", 0}}, {{"children", {0}}, {"translation", {1, 0, 0}}}, {{"mesh", 0}}};
    const Scene s = load_gltf_json("noscene", g);
    ASSERT_EQ(s.draws.size(), 2u);  // node 1 (-> node 0) and node 2; node 0 is not a root
    EXPECT_EQ(s.draws[0].model[3].x, 1.0);
    EXPECT_EQ(s.draws[1].model[3].x, 0.0);
}

TEST(SceneGltf, SparseAndQuantizedPositions) {
    std::string buf;
    append_pod<int16_t>(buf, {0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0});  // normalized SHORT xyz + pad
    const size_t sp = buf.size();                                              // 24
    append_pod<uint8_t>(buf, {2, 0, 0, 0});                                   // sparse index 2
    append_pod<float>(buf, {0.5f, 0.25f, 1.0f});                              // sparse value
    json g = gltf_with_buffer(buf);
    g["extensionsUsed"] = {"KHR_mesh_quantization"};
    g["extensionsRequired"] = {"KHR_mesh_quantization"};
    g["bufferViews"] = {{{"buffer", 0}, {"byteLength", 24}, {"byteStride", 8}},
                        {{"buffer", 0}, {"byteOffset", sp}, {"byteLength", 1}},
                        {{"buffer", 0}, {"byteOffset", sp + 4}, {"byteLength", 12}}};
    g["accessors"] = {{{"bufferView", 0}, {"componentType", 5122}, {"normalized", true}, {"count", 3}, {"type", "VEC3"}},
                      {{"componentType", 5126}, {"count", 3}, {"type", "VEC3"},  // zeros + sparse
                       {"sparse", {{"count", 1}, {"indices", {{"bufferView", 1}, {"componentType", 5121}}},
                                   {"values", {{"bufferView", 2}}}}}}};
    g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}, {{"attributes", {{"POSITION", 1}}}}}}}};
    g["nodes"] = {{{"mesh", 0}}};
    const Scene s = load_gltf_json("quant", g);
    ASSERT_EQ(s.draws.size(), 2u);
    const auto& q = s.draws[0].mesh->positions;
    EXPECT_EQ(q[1], glm::dvec3(1, 0, 0));
    EXPECT_EQ(q[2], glm::dvec3(0, 1, 0));
    const auto& z = s.draws[1].mesh->positions;
    EXPECT_EQ(z[0], glm::dvec3(0, 0, 0));
    EXPECT_EQ(z[2], glm::dvec3(0.5, 0.25, 1.0));
}

TEST(SceneGltf, GlbWithBinChunkAndAspectRatioCamera) {
    json g;
    g["asset"] = {{"version", "2.0"}};
    std::string bin = quad_positions();
    append_pod<uint8_t>(bin, {0, 1, 2, 0, 2, 3, 0, 0});
    g["buffers"] = {{{"byteLength", bin.size()}}};
    g["bufferViews"] = {{{"buffer", 0}, {"byteLength", 48}}, {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 6}}};
    g["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                      {{"bufferView", 1}, {"componentType", 5121}, {"count", 6}, {"type", "SCALAR"}}};
    g["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}};
    g["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 1}, {"aspectRatio", 2.0}}}}};
    g["nodes"] = {{{"mesh", 0}}, {{"camera", 0}, {"translation", {0.5, 0.5, 4}}}};
    g["scenes"] = {{{"nodes", {0, 1}}}};
    g["scene"] = 0;
    std::string js = g.dump();
    while (js.size() % 4) js += ' ';
    std::string glb = "glTF";
    const uint32_t total = uint32_t(12 + 8 + js.size() + 8 + bin.size());
    append_pod<uint32_t>(glb, {2u, total, uint32_t(js.size()), 0x4E4F534Au});
    glb += js;
    append_pod<uint32_t>(glb, {uint32_t(bin.size()), 0x004E4942u});
    glb += bin;
    const Scene s = load_scene_file(write_temp("bin.glb", glb));
    EXPECT_EQ(s.triangle_count(), 2u);
    EXPECT_EQ(s.width, 1200);  // 600 * aspectRatio 2
    EXPECT_EQ(s.height, 600);
    EXPECT_EQ(s.camera.zfar, 0.0);  // no zfar: infinite
    EXPECT_DOUBLE_EQ(visible_vertex_fraction(s), 1.0);
    // Truncating the file anywhere must give InputError, never a crash.
    for (size_t cut : {size_t(3), size_t(12), size_t(19), size_t(40), glb.size() - 30, glb.size() - 1})
        expect_input_error([&] { load_scene_file(write_temp("cut.glb", glb.substr(0, cut))); }, {"cut.glb"});
}

// ============================================================================
// Bad inputs (testbench/data/bad)
// ============================================================================
struct BadCase {
    const char* file;
    const char* needle;
};

TEST(SceneBadInput, EveryFileGivesOneLineInputError) {
    const BadCase cases[] = {
        {"index_out_of_range.gltf", "meshes[0].primitives[0].indices: index 17 >= vertex count 3"},
        {"wrong_type_count.gltf", "accessors[0].count: must be an integer"},
        {"wrong_type_children.gltf", "nodes[0].children: must be an array"},
        {"wrong_type_primitives.gltf", "meshes[0].primitives: must be an array"},
        {"negative_index.gltf", "nodes[0].mesh"},
        {"mesh_ref_out_of_range.gltf", "nodes[0].mesh: index 4 out of range"},
        {"missing_bin.gltf", "does_not_exist.bin"},
        {"nan_position.gltf", "attributes.POSITION"},
        {"inf_position.gltf", "not finite"},
        {"node_cycle.gltf", "cycle"},
        {"node_self_child.gltf", "cycle"},
        {"no_root_node.gltf", "no root node"},
        {"node_dag_explosion.gltf", "node instances"},
        {"stride_too_small.gltf", "bufferViews[0].byteStride"},
        {"stride_out_of_range.gltf", "bufferViews[0].byteStride"},
        {"accessor_exceeds_bufferview.gltf", "accessors[0]"},
        {"accessor_offset_overflow.gltf", "accessors[0]"},
        {"bufferview_exceeds_buffer.gltf", "bufferViews[1]"},
        {"position_vec2.gltf", "POSITION needs VEC3"},
        {"bad_accessor_type.gltf", "accessors[0].type"},
        {"index_float.gltf", "indices"},
        {"index_signed_int.gltf", "accessors[1].componentType"},
        {"position_uint.gltf", "not supported"},
        {"triangles_count_not_multiple_of_3.gltf", "multiple of 3"},
        {"bad_mode.gltf", "mode"},
        {"matrix_and_trs.gltf", "nodes[0].matrix"},
        {"zero_quaternion.gltf", "nodes[0].rotation"},
        {"matrix_wrong_length.gltf", "nodes[0].matrix"},
        {"draco_required.gltf", "not supported"},
        {"scene_out_of_range.gltf", "scene"},
        {"version_1.gltf", "asset.version"},
        {"missing_asset.gltf", "asset"},
        {"deep_nesting.gltf", "nesting"},
        {"orthographic_camera.gltf", "not supported"},
        {"camera_zfar_below_znear.gltf", "cameras[0].perspective.zfar"},
        {"camera_yfov_out_of_range.gltf", "cameras[0].perspective.yfov"},
        {"camera_missing_perspective.gltf", "cameras[0].perspective"},
        {"sparse_index_out_of_range.gltf", "accessors[0].sparse.indices"},
        {"sparse_count_exceeds.gltf", "accessors[0].sparse.count"},
        {"buffer_shorter_than_bytelength.gltf", "tinygltf"},
        {"bad_data_uri.gltf", "tinygltf"},
        {"buffer_without_uri.gltf", "buffers[0].uri"},
        {"duplicate_key.gltf", "duplicate"},
        {"not_json.gltf", "JSON syntax error"},
        {"empty.gltf", "JSON syntax error"},
        {"truncated_json.gltf", "JSON syntax error"},
        {"json_array_root.gltf", "must be an object"},
        {"number_overflow.gltf", "overflow"},
        {"binary_garbage.gltf", "JSON"},
        {"truncated.glb", "truncated"},
        {"truncated_header.glb", "truncated"},
        {"glb_json_chunk_overflow.glb", "GLB chunk 0"},
        {"glb_version_1.glb", "version 1"},
        {"glb_bin_too_short.glb", "buffers[0].byteLength"},
        {"glb_missing_bin_chunk.glb", "BIN chunk"},
        {"scene_unknown_key.json", "objects[2].trnasform"},
        {"scene_unknown_camera_key.json", "camera.fov"},
        {"scene_unknown_transform_key.json", "objects[0].transform.rotate"},
        {"scene_unknown_top_key.json", "resolution: unknown key"},
        {"scene_width_string.json", "width: must be an integer"},
        {"scene_width_zero.json", "width"},
        {"scene_height_too_big.json", "height"},
        {"scene_width_fraction.json", "width"},
        {"scene_bad_compare.json", "objects[0].state.compare"},
        {"scene_bad_cull.json", "objects[0].state.cull"},
        {"scene_depth_write_string.json", "objects[0].state.depth_write"},
        {"scene_missing_gltf.json", "no_such_file.gltf"},
        {"scene_bad_gltf.json", "cycle"},
        {"scene_unknown_type.json", "objects[1].type"},
        {"scene_sphere_segments.json", "objects[1].segments"},
        {"scene_sphere_radius.json", "objects[1].radius"},
        {"scene_sphere_rings_fraction.json", "objects[1].rings"},
        {"scene_plane_subdiv_len.json", "objects[2].subdivisions"},
        {"scene_terrain_too_big.json", "objects[3].resolution"},
        {"scene_sphere_field_count.json", "objects[3].count"},
        {"scene_sphere_field_region.json", "objects[3].region"},
        {"scene_type_not_string.json", "objects[0].type"},
        {"scene_type_and_gltf.json", "objects[0]"},
        {"scene_object_without_type.json", "objects[3]"},
        {"scene_camera_target_is_position.json", "camera.target"},
        {"scene_camera_up_parallel.json", "camera.up"},
        {"scene_camera_zfar_below_znear.json", "camera.zfar"},
        {"scene_camera_znear_zero.json", "camera.znear"},
        {"scene_camera_yfov.json", "camera.yfov_deg"},
        {"scene_camera_position_len.json", "camera.position"},
        {"scene_camera_gltf_without_object.json", "camera.gltf"},
        {"scene_camera_gltf_out_of_range.json", "camera.gltf"},
        {"scene_camera_gltf_orthographic.json", "not supported"},
        {"scene_camera_gltf_mixed.json", "camera.position"},
        {"scene_objects_not_array.json", "objects"},
        {"scene_objects_missing.json", "objects"},
        {"scene_empty_auto_frame.json", "auto-frame"},
        {"scene_matrix_and_translate.json", "objects[0].transform.translate"},
        {"scene_scale_zero.json", "objects[0].transform.scale"},
        {"scene_two_rotations.json", "objects[0].transform.rotate_axis_angle"},
        {"scene_translate_string.json", "objects[0].transform.translate[1]"},
        {"scene_box_size_len.json", "objects[0].size"},
        {"scene_not_json.json", "JSON syntax error"},
        {"scene_root_array.json", "must be an object"},
        {"scene_trailing_garbage.json", "JSON syntax error"},
        {"scene_duplicate_key.json", "duplicate"},
        {"scene_number_overflow.json", "overflow"},
        {"scene_unknown_extension.txt", "unknown scene file extension"},
        {"scene_no_extension", "unknown scene file extension"},
        {"anim_bad_interpolation.gltf", "animations[0].samplers[0].interpolation: invalid value \"SMOOTH\""},
        {"anim_bad_path.gltf", "animations[0].channels[0].target.path: invalid value \"position\""},
        {"anim_cubicspline_one_key.gltf", "animations[0].samplers[0].output: accessors[2] CUBICSPLINE needs at least"},
        {"anim_duplicate_target.gltf", "animations[0].channels[1].target: nodes[0] translation is animated by"},
        {"anim_input_not_float.gltf", "animations[0].samplers[0].input: accessors[1]: componentType UNSIGNED_SHORT not allowed"},
        {"anim_input_not_scalar.gltf", "animations[0].samplers[0].input: accessors[1] has type VEC2, animation"},
        {"anim_matrix_node.gltf", "animations[0].channels[0].target.node: nodes[0] has a matrix; animated"},
        {"anim_nan_output.gltf", "animations[0].samplers[0].output: accessors[2] element 1 component 0"},
        {"anim_negative_time.gltf", "animations[0].samplers[0].input: keyframe time 0 = -1 is negative"},
        {"anim_output_count.gltf", "animations[0].samplers[0].output: accessors[2] has 6 output values,"},
        {"anim_rotation_vec3.gltf", "animations[0].samplers[0].output: accessors[2] has type VEC3, rotation"},
        {"anim_sampler_out_of_range.gltf", "animations[0].channels[0].sampler: index 3 out of range"},
        {"anim_times_not_increasing.gltf", "animations[0].samplers[0].input: keyframe times must be strictly"},
        {"anim_translation_short.gltf", "animations[0].samplers[0].output: accessors[2]: componentType SHORT not allowed"},
        {"anim_weights_output_count.gltf", "animations[0].samplers[0].output: accessors[4] has count 2, LINEAR"},
        {"anim_weights_without_targets.gltf", "animations[0].channels[0].target.path: weights: nodes[0] has no mesh with morph targets"},
        {"anim_zero_quaternion_key.gltf", "animations[0].samplers[0].output: accessors[2] rotation keyframe 1 is"},
        {"morph_node_weights_length.gltf", "nodes[0].weights: has 1 elements, meshes[0] has"},
        {"morph_target_count_mismatch.gltf", "meshes[0].primitives[1].targets: has 1 morph targets, primitives[0] has 2"},
        {"morph_target_vertex_count.gltf", "meshes[0].primitives[0].targets[0].POSITION: accessors[2] has count 2, POSITION has 3"},
        {"morph_weights_length.gltf", "meshes[0].weights: has 3 elements, the mesh"},
        {"scene_camera_close_target_is_position.json", "camera.close.target: must differ from camera.close.position"},
        {"scene_camera_close_unknown_key.json", "camera.close.fov: unknown key"},
        {"scene_camera_close_up_parallel.json", "camera.close.up: parallel to the view direction"},
        {"scene_chess_piece_detail.json", "objects[0].detail: value 0 out of range [1, 256]"},
        {"scene_chess_piece_missing.json", "objects[0].piece: required key missing"},
        {"scene_chess_piece_unknown.json", "objects[0].piece: unknown piece \"knight\""},
        {"scene_deform_bad_axis.json", "objects[0].motion.deform.axis: unknown axis \"w\""},
        {"scene_deform_bad_type.json", "objects[0].motion.deform.type: unknown deformer \"wobble\""},
        {"scene_deform_bend_too_far.json", "objects[0].motion.deform.angle_deg: bend angle must be in [-360, 360]"},
        {"scene_deform_flat_axis.json", "objects[0].motion.deform: the mesh has no extent"},
        {"scene_deform_missing_angle.json", "objects[0].motion.deform.angle_deg: required key missing"},
        {"scene_deform_sphere_field.json", "objects[0].motion.deform: unknown key for type \"sphere_field\""},
        {"scene_deform_toward_equals_axis.json", "objects[0].motion.deform.toward: must differ from axis"},
        {"scene_gltf_animation_index.json", "animation index 2 out of range (2 animations)"},
        {"scene_gltf_animation_name.json", "no animation named \"walk\" (the file has \"slide\", \"lift\")"},
        {"scene_gltf_animation_type.json", "objects[0].animation: must be an index, a"},
        {"scene_gltf_bad_animation_file.json", "samplers[0].input: keyframe times must be strictly increasing"},
        {"scene_gltf_motion_unknown_key.json", "objects[0].motion.deform: unknown key"},
        {"scene_lathe_profile_not_pairs.json", "objects[0].profile[1]: must have 2 elements, got 3"},
        {"scene_lathe_profile_open.json", "objects[0].profile: first point must be on the axis"},
        {"scene_lathe_profile_short.json", "objects[0].profile: needs at least 3 points, got 2"},
        {"scene_lens_aspect_zero.json", "camera.lens.aspect: value 0 out of range"},
        {"scene_lens_both_forms.json", "camera.lens.f_number: not allowed together with aperture_radius"},
        {"scene_lens_f_number_without_focal_length.json", "camera.lens.focal_length: required with f_number"},
        {"scene_lens_f_number_zero.json", "camera.lens.f_number: value 0 out of range"},
        {"scene_lens_focus_both.json", "camera.lens.focus_point: not allowed together with focus_distance"},
        {"scene_lens_focus_missing.json", "camera.lens.focus_distance: required when the aperture is > 0"},
        {"scene_lens_focus_point_behind.json", "camera.lens.focus_point: not in front of the camera"},
        {"scene_lens_focus_zero.json", "camera.lens.focus_distance: value 0 out of range"},
        {"scene_lens_negative_aperture.json", "camera.lens.aperture_radius: value -0.1 out of range [0.0, inf]"},
        {"scene_lens_unknown_key.json", "camera.lens.radius: unknown key"},
        {"scene_motion_not_object.json", "objects[1].motion: must be an object, got an array"},
        {"scene_motion_transform_close_bad.json", "objects[1].motion.transform_close.scale: must be non-zero"},
        {"scene_motion_unknown_key.json", "objects[1].motion.translate: unknown key for type \"sphere\""},
        {"scene_pose_close_without_tube.json", "objects[0].motion.pose_close: unknown key for type \"box\""},
        {"scene_shutter_close_before_open.json", "shutter.close: must be >= shutter.open"},
        {"scene_shutter_string.json", "shutter.open: must be a number, got a string"},
        {"scene_shutter_unknown_key.json", "shutter.length: unknown key"},
        {"scene_skinned_tube_bones.json", "objects[0].bones: value 9 out of range [1, 8]"},
        {"scene_skinned_tube_pose_close_length.json", "objects[0].motion.pose_close: must have 2 elements, got 3"},
        {"scene_skinned_tube_pose_length.json", "objects[0].pose: must have 3 elements, got 2"},
        {"scene_skinned_tube_taper.json", "objects[0].taper: value 1.0 out of range [0.0, 1.0)"},
        {"scene_sphere_field_motion_no_speed.json", "objects[0].motion.speed: required key missing"},
        {"scene_sphere_field_negative_speed.json", "objects[0].motion.speed: need 0 <= min <= max"},
        {"scene_sphere_field_speed_range.json", "objects[0].motion.speed: need 0 <= min <= max"},
        {"scene_sphere_field_static_fraction.json", "objects[0].motion.static_fraction: value 1.5 out of range [0.0, 1.0]"},
        {"skin_ibm_count.gltf", "skins[0].inverseBindMatrices: accessors[4] has count 1 <"},
        {"skin_ibm_not_mat4.gltf", "skins[0].inverseBindMatrices: accessors[4] has type MAT3, inverseBindMatrices"},
        {"skin_joint_node_out_of_range.gltf", "skins[0].joints[1]: index 7 out of range"},
        {"skin_joint_out_of_range.gltf", "meshes[0].primitives[0].attributes.JOINTS_0: joint index 5 >= joints"},
        {"skin_joint_two_parents.gltf", "skins[0].joints[1]: nodes[2] has several parents; its"},
        {"skin_joints_count_mismatch.gltf", "meshes[0].primitives[0].attributes.JOINTS_0: accessors[4] has count 2, POSITION has 3"},
        {"skin_joints_float.gltf", "attributes.JOINTS_0: accessors[4]: componentType FLOAT not allowed for JOINTS"},
        {"skin_missing_weights.gltf", "meshes[0].primitives[0].attributes.JOINTS_0: WEIGHTS_0 missing"},
        {"skin_no_joints_attribute.gltf", "nodes[0].skin: meshes[0].primitives[0] has no JOINTS_0/WEIGHTS_0 for"},
        {"skin_weights_negative.gltf", "meshes[0].primitives[0].attributes.WEIGHTS_0: weight -0.5 of vertex 1 is negative"},
        {"skin_weights_zero.gltf", "meshes[0].primitives[0].attributes.WEIGHTS_0: weights of vertex 1 sum to 0"},
        {"skin_without_mesh.gltf", "nodes[3].skin: a node with a skin needs a mesh"},
        {"does_not_exist.json", "cannot open"},
        {"does_not_exist.gltf", "cannot open"},
    };
    std::set<std::string> covered;
    for (const auto& c : cases) {
        SCOPED_TRACE(c.file);
        const std::string path = kBad + c.file;
        expect_input_error([&] { load_scene_file(path); }, {path, c.needle});
        covered.insert(c.file);
    }
    // Every file in the directory is exercised by the table above.
    FILE* ls = ::popen(("ls -1 '" + kBad + "'").c_str(), "r");
    ASSERT_NE(ls, nullptr);
    char line[512];
    while (std::fgets(line, sizeof line, ls)) {
        std::string f(line);
        while (!f.empty() && (f.back() == '\n' || f.back() == '\r')) f.pop_back();
        EXPECT_TRUE(covered.count(f)) << "bad input " << f << " has no test case";
    }
    ::pclose(ls);
}

TEST(SceneBadInput, IndexMessageFormat) {
    expect_input_error([] { load_scene_file(kBad + "index_out_of_range.gltf"); },
                       {kBad + "index_out_of_range.gltf: meshes[0].primitives[0].indices: index 17 >= vertex count 3"});
}

// ============================================================================
// Real Khronos samples (Debian assimp-testmodels)
// ============================================================================
TEST(SceneAssimpModels, BadFilesGiveInputError) {
    SKIP_IF_NO_ASSETS();
    const BadCase cases[] = {
        {"IndexOutOfRange/IndexOutOfRange.gltf", "index 255 >= vertex count 24"},
        {"IndexOutOfRange/AllIndicesOutOfRange.gltf", "indices"},
        {"MissingBin/BoxTextured.gltf", "BoxTextured0.bin"},
        {"wrongTypes/badArray.gltf", "meshes[0].primitives: must be an array"},
        {"wrongTypes/badExtension.gltf", "KHR_texture_transform: must be an object"},
        {"wrongTypes/badNumber.gltf", "materials[0].normalTexture"},
        {"wrongTypes/badObject.gltf", "materials[0].pbrMetallicRoughness: must be an object"},
        {"wrongTypes/badString.gltf", "scenes[0].name: must be a string"},
        {"wrongTypes/badUint.gltf", "baseColorTexture.index"},
        {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "not finite"},
        {"RecursiveNodes/RecursiveNodes.gltf", "cycle"},
        {"IncorrectVertexArrays/Cube.gltf", "bufferViews[2]"},
        {"SchemaFailures/sceneWrongType.gltf", "scene: must be an integer"},
        {"draco/2CylinderEngine.gltf", "KHR_draco_mesh_compression"},
        {"TestNoRootNode/NoScene.gltf", "scene"},
        {"TestNoRootNode/SceneWithoutNodes.gltf", "no triangle"},
        {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_00.gltf", "no triangle"},  // points
        {"glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_01.gltf", "no triangle"},  // lines
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.file);
        const std::string path = kAssimp + c.file;
        expect_input_error([&] { load_scene_file(path); }, {path, c.needle});
    }
}

TEST(SceneAssimpModels, TwoCylinderEngine) {
    SKIP_IF_NO_ASSETS();
    const std::string path = kAssimp + "2CylinderEngine-glTF-Binary/2CylinderEngine.glb";
    const auto t0 = std::chrono::steady_clock::now();
    const Scene s = load_scene_file(path);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(sec, 0.5);
    EXPECT_EQ(s.name, "2CylinderEngine");
    EXPECT_EQ(s.triangle_count(), 121496u);
    EXPECT_EQ(s.draws.size(), 115u);
    // Its camera: aspectRatio 1 -> 600x600, yfov 0.314, znear 0.05, zfar 1e6.
    EXPECT_EQ(s.width, 600);
    EXPECT_EQ(s.height, 600);
    EXPECT_NEAR(s.camera.yfov_rad, 0.3143463730812073, 1e-7);
    EXPECT_NEAR(s.camera.znear, 0.05, 1e-7);
    EXPECT_GT(visible_vertex_fraction(s), 0.3);
    // Instanced meshes share Mesh objects.
    std::set<const Mesh*> unique;
    for (const auto& d : s.draws) unique.insert(d.mesh.get()), expect_valid_mesh(*d.mesh);
    EXPECT_LT(unique.size(), s.draws.size());
}

TEST(SceneAssimpModels, PrimitiveModesAgreeWithTriangleLists) {
    SKIP_IF_NO_ASSETS();
    const std::string dir = kAssimp + "glTF-Asset-Generator/Mesh_PrimitiveMode/";
    // 04/11 strips, 05/12 fans, 06/13/14/15 lists: all the same square, facing the same way.
    auto normal_sum = [](const Scene& s) {
        glm::dvec3 n(0);
        for (const auto& d : s.draws)
            for (size_t t = 0; t < d.mesh->triangle_count(); ++t)
                n += glm::dvec3(d.model * glm::dvec4(tri_normal(*d.mesh, t), 0.0));
        return n;
    };
    const glm::dvec3 ref = normal_sum(load_scene_file(dir + "Mesh_PrimitiveMode_06.gltf"));
    ASSERT_GT(glm::length(ref), 0.0);
    for (const char* m : {"04", "05", "11", "12", "13", "14", "15"}) {
        SCOPED_TRACE(m);
        const Scene s = load_scene_file(dir + "Mesh_PrimitiveMode_" + m + ".gltf");
        EXPECT_EQ(s.triangle_count(), 2u);
        const glm::dvec3 n = normal_sum(s);
        EXPECT_GT(glm::dot(n, ref), 0.99 * glm::length(n) * glm::length(ref));
        for (const auto& d : s.draws)
            for (size_t t = 0; t < d.mesh->triangle_count(); ++t)
                EXPECT_GT(glm::dot(tri_normal(*d.mesh, t), ref), 0.0) << "triangle " << t;
    }
}

TEST(SceneAssimpModels, CamerasFile) {
    SKIP_IF_NO_ASSETS();
    const std::string path = kAssimp + "cameras/Cameras.gltf";
    const Scene s = load_scene_file(path);  // first camera node: perspective
    EXPECT_EQ(s.width, 600);                 // aspectRatio 1
    EXPECT_NEAR(s.camera.yfov_rad, 0.7, 1e-12);
    const glm::dvec4 eye = glm::inverse(s.camera.view) * glm::dvec4(0, 0, 0, 1);
    EXPECT_NEAR(eye.x, 0.5, 1e-12);
    EXPECT_NEAR(eye.y, 0.5, 1e-12);
    EXPECT_NEAR(eye.z, 3.0, 1e-12);
    // cameras[1] is orthographic: selecting it is an error.
    const std::string sj = write_temp("cams.json", R"({"camera": {"gltf": 1}, "objects": [{"gltf": ")" + path + R"("}]})");
    expect_input_error([&] { load_scene_file(sj); }, {"cams.json: camera.gltf", "orthographic", "not supported"});
    const std::string sj0 = write_temp("cams0.json", R"({"width": 100, "height": 100, "camera": {"gltf": 0},
        "objects": [{"gltf": ")" + path + R"(", "transform": {"translate": [0, 0, -1]}}]})");
    const Scene t = load_scene_file(sj0);
    const glm::dvec4 eye2 = glm::inverse(t.camera.view) * glm::dvec4(0, 0, 0, 1);
    EXPECT_NEAR(eye2.z, 2.0, 1e-12);  // object transform applies to the camera node too
}

TEST(SceneAssimpModels, OtherGoodSamplesLoad) {
    SKIP_IF_NO_ASSETS();
    const std::pair<const char*, size_t> cases[] = {
        {"ClearCoat-glTF/ClearCoatTest.gltf", 37116},
        {"BoxBadNormals-glTF-Binary/BoxBadNormals.glb", 12},
        {"glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf", 12},
        {"textureTransform/TextureTransformTest.gltf", 24},
        {"simple_skin/simple_skin.gltf", 8},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.first);
        const Scene s = load_scene_file(kAssimp + c.first);
        EXPECT_EQ(s.triangle_count(), c.second);
        EXPECT_GT(visible_vertex_fraction(s), 0.99);  // auto-framed
    }
}
