// System tests against an independent oracle: a double-precision ray caster
// in camera space (testbench/system/raycast.h) that shares no code with the
// pipeline's clip-space records, edge functions or depth descriptors. Per
// scene it reports the fraction of samples on which both see the same
// surface (both miss, or both hit with |d_pipe - d_ray| < 1e-4) and, over
// "clean" samples (no edge within 0.02 px, no other surface within 1e-4 in d,
// not at the near/far plane), the largest depth error in LSBs: raw, and in
// excess of what vertex snapping may move a static triangle (|grad d| / 512).
// Each TEST runs one frame (SystemC elaborates once a process).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>

#include <glm/gtc/matrix_transform.hpp>

#include "rtl_models/depth_function.h"
#include "rtl_models/procedural.h"
#include "rtl_models/scene.h"
#include "testbench/system/raycast.h"
#include "tlm/config.h"
#include "tlm/system.h"

using namespace stochz;

namespace {

constexpr int kW = 160, kH = 96;

Scene base_scene(const std::string& name) {
    Scene s;
    s.name = name;
    s.source = "<test>";
    s.width = kW;
    s.height = kH;
    Camera& c = s.camera;
    c.znear = 0.5;
    c.zfar = 60.0;
    c.yfov_rad = 0.8;
    c.proj = make_perspective_d3d(c.yfov_rad, double(kW) / kH, c.znear, c.zfar);
    c.view = make_look_at({0.0, 3.0, 9.0}, {0.0, 0.8, 0.0}, {0.0, 1.0, 0.0});
    c.view_close = c.view;
    return s;
}

Draw& add(Scene& s, std::shared_ptr<const Mesh> m, const glm::dmat4& model, const std::string& name,
          RenderState st = {}) {
    Draw d;
    d.mesh = std::move(m);
    d.model = model;
    d.model_close = model;
    d.state = st;
    d.name = name;
    s.draws.push_back(d);
    return s.draws.back();
}

glm::dmat4 T(double x, double y, double z) { return glm::translate(glm::dmat4(1.0), glm::dvec3(x, y, z)); }
glm::dmat4 Rot(double deg, glm::dvec3 axis) { return glm::rotate(glm::dmat4(1.0), glm::radians(deg), glm::normalize(axis)); }

// Ground, three boxes, three spheres: occlusion, silhouettes, a grazing floor.
void populate(Scene& s) {
    using namespace procedural;
    add(s, make_plane(24.0, 24.0, 6, 6), glm::dmat4(1.0), "ground");
    auto box = make_box({1.0, 1.0, 1.0});
    auto sph = make_sphere(1.0, 16, 10);
    add(s, box, T(-2.2, 0.6, 0.5) * Rot(25, {0, 1, 0}) * glm::scale(glm::dmat4(1.0), glm::dvec3(1.2)), "box0");
    add(s, box, T(1.8, 0.75, -1.5) * Rot(-35, {0, 1, 0}) * glm::scale(glm::dmat4(1.0), glm::dvec3(1.5)), "box1");
    add(s, box, T(0.3, 0.4, 2.6) * Rot(10, {1, 1, 0}) * glm::scale(glm::dmat4(1.0), glm::dvec3(0.8)), "box2");
    add(s, sph, T(0.0, 1.0, -0.2), "sphere0");
    add(s, sph, T(-1.0, 0.7, 2.2) * glm::scale(glm::dmat4(1.0), glm::dvec3(0.7)), "sphere1");
    add(s, sph, T(3.2, 1.3, 1.2) * glm::scale(glm::dmat4(1.0), glm::dvec3(0.9)), "sphere2");
}

void translate_objects(Scene& s) {
    const glm::dvec3 v[] = {{0.6, 0.0, 0.2}, {-0.5, 0.3, 0.0}, {0.0, 0.0, 0.8}, {0.9, 0.2, -0.4}, {-0.4, -0.2, 0.3}, {0.0, 0.7, 0.0}};
    int k = 0;
    for (Draw& d : s.draws) {
        if (d.name == "ground") continue;
        const glm::dvec3& m = v[k++ % 6];
        d.model_close = T(m.x, m.y, m.z) * d.model;
        d.rigid_motion = true;
    }
}

void rotate_objects(Scene& s) {
    int k = 0;
    for (Draw& d : s.draws) {
        if (d.name == "ground") continue;
        const double deg = 25.0 + 12.0 * k;
        const glm::dvec3 axis = k % 2 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 1, 0.3);
        d.model_close = d.model * Rot(deg, axis);
        d.rigid_motion = true;
        ++k;
    }
}

void set_lens(Scene& s, double radius, double focus) {
    s.camera.lens.aperture_radius = radius;
    s.camera.lens.focus_distance = focus;
    s.camera.lens.aspect = 1.0;
}

// Bounds (measured values: docs/NUMERICS.md, "5D path against an independent ray caster").
// agree: both miss, or both hit with |d_pipe - d_ray| < 1e-4, over all samples; measured
//   >= 99.999% everywhere (only silhouette samples within the snapping distance differ).
constexpr double kAgreeMinPct = 99.9;
// Clean samples must be the large majority, or the checks below are vacuous (dense
// meshes at 240x135 put 10% of the samples within 0.02 px of some edge).
constexpr double kCleanMinPct = 80.0;
// Error beyond what the documented input rounding allows (vertex snapping of static
// triangles, the fp32 clip-space record): quantisation (0.5 LSB unorm) plus the fp32
// descriptor's own evaluation. Measured <= 0.75 LSB (0.50 in unorm16).
constexpr double kBeyondAllowanceMaxLsb = 2.0;
// Raw error of moving / defocused triangles (no snapping on that path), per format.
// Measured 0.505 / 5.7 / 4.3 / 39 (complementary counts ulps of 1 - d, 16x finer at d ~ 0.94).
double err_5d_bound(DepthFormat f) {
    switch (f) {
        case DepthFormat::Unorm16: return 0.52;
        case DepthFormat::Unorm24: return 8.0;
        case DepthFormat::Float32: return 8.0;
        case DepthFormat::Float32Complementary: return 64.0;
        default: return 8.0;
    }
}

// shows_problem: the configuration is expected to exceed the allowance (a
// demonstration that the scene troubles it), not to stay within it.
void run_and_compare(Scene scene, std::vector<DepthFunctionKind> want_kinds, std::vector<std::string> sets = {},
                     bool shows_problem = false) {
    nlohmann::json cfgj = default_config_json();
    for (auto& s : sets) apply_set(cfgj, s);
    Config cfg = parse_config(cfgj, "test");
    scene = resolve_scene_size(scene, cfg);
    const DepthFormat fmt = cfg.depth.format;
    RunOptions opt;
    opt.keep_triangles = true;
    auto w0 = std::chrono::steady_clock::now();
    FrameResult r = run_frame(scene, cfg, cfgj, opt);
    auto w1 = std::chrono::steady_clock::now();
    stochz_ray::RayScene rs = stochz_ray::build_ray_scene(scene);
    std::vector<stochz_ray::RaySample> ray = stochz_ray::cast_frame(rs, int(cfg.scene.spp), cfg.scene.seed);
    auto w2 = std::chrono::steady_clock::now();
    ASSERT_EQ(ray.size(), r.depth.size());

    // Descriptor kinds the rasterizer used.
    std::map<DepthFunctionKind, size_t> kinds;
    size_t static_tris = 0;
    for (const ClipTriangle& t : r.triangles) {
        if (t.is_static()) ++static_tris;
        else ++kinds[choose_depth_function(t, cfg.raster.defocus_coefficients == 6)];
    }
    std::string kind_str = "static:" + std::to_string(static_tris);
    for (auto& kv : kinds) kind_str += std::string(" ") + depth_function_name(kv.first) + ":" + std::to_string(kv.second);
    for (DepthFunctionKind k : want_kinds) EXPECT_GT(kinds[k], 0u) << "no " << depth_function_name(k) << " triangle";

    const uint32_t clearw = clear_word(fmt);
    size_t agree = 0, clean = 0, clean_hit = 0, clean_mismatch = 0, pipe_hits = 0, ray_hits = 0;
    double max_err = 0, max_excess = 0, max_err_any = 0, max_excess_snap = 0, max_snap_ratio = 0, max_moving_err = 0;
    size_t worst = 0, first_mismatch = SIZE_MAX;
    for (size_t i = 0; i < ray.size(); ++i) {
        const bool ph = r.depth[i] != clearw, rh = ray[i].tri >= 0;
        const double dp = decode_depth(fmt, r.depth[i]), dr = ray[i].d;
        pipe_hits += ph;
        ray_hits += rh;
        const bool same = (!ph && !rh) || (ph && rh && std::abs(dp - dr) < 1e-4);
        agree += same;
        if (!ray[i].clean) {
            if (ph && rh && same) max_err_any = std::max(max_err_any, std::abs(dp - dr) / lsb_at(fmt, dr));
            continue;
        }
        ++clean;
        if (!same) {
            if (first_mismatch == SIZE_MAX) first_mismatch = i;
            ++clean_mismatch;
            continue;
        }
        if (!ph) continue;
        ++clean_hit;
        const double lsb = lsb_at(fmt, dr);
        const double err = std::abs(dp - dr) / lsb;
        // What the pipeline's documented input rounding may do (docs/NUMERICS.md):
        //  - static triangles snap to the 1/256 grid: a vertex moves by <= 1/512 px in x
        //    and in y, which moves the plane's depth by <= |grad d|_1 / 512;
        //  - the fp32 clip-space record rounds each coordinate by <= 2^-24 relative: the
        //    projected vertex moves by <= 2^-23 ndc_extent (NDC) and its z/w by <= 2^-23 d.
        const stochz_ray::RayTriangle& vt = rs.tris[size_t(ray[i].tri)];
        const bool snapped = !vt.moving && rs.R == 0.0;
        const double snap_allow = snapped ? ray[i].grad / 512.0 : 0.0;
        const double rec_allow = ray[i].grad * 0x1p-23 * vt.ndc_extent * 0.5 * std::max(scene.width, scene.height) +
                                 0x1p-23 * dr;
        const double e_abs = std::abs(dp - dr);
        const double excess_snap = std::max(0.0, e_abs - snap_allow) / lsb;
        const double excess = std::max(0.0, e_abs - snap_allow - rec_allow) / lsb;
        max_err = std::max(max_err, err);
        max_excess_snap = std::max(max_excess_snap, excess_snap);
        if (snapped) max_snap_ratio = std::max(max_snap_ratio, e_abs / (snap_allow + rec_allow));
        else max_moving_err = std::max(max_moving_err, err);
        if (excess > max_excess) { max_excess = excess; worst = i; }
    }
    const double n = double(ray.size());
    const double agree_pct = 100.0 * agree / n, clean_pct = 100.0 * clean / n;
    std::printf("[raycast] scene=%s format=%s spp=%u size=%dx%d samples=%zu agree=%.3f%% clean=%.2f%% "
                "clean_mismatch=%zu max_err_lsb=%.3f max_err_5d_lsb=%.3f beyond_snap_lsb=%.3f "
                "beyond_snap_fp32rec_lsb=%.3f static_err_over_allowance=%.3f max_err_unclean_lsb=%.2f "
                "pipe_hits=%zu ray_hits=%zu tris=%zu [%s] frame_s=%.2f ray_s=%.2f\n",
                scene.name.c_str(), format_name(fmt), cfg.scene.spp, scene.width, scene.height, ray.size(),
                agree_pct, clean_pct, clean_mismatch, max_err, max_moving_err, max_excess_snap, max_excess,
                max_snap_ratio, max_err_any, pipe_hits, ray_hits,
                rs.tris.size(), kind_str.c_str(), std::chrono::duration<double>(w1 - w0).count(),
                std::chrono::duration<double>(w2 - w1).count());
    if (max_excess > 0) {
        const size_t i = worst, spp = cfg.scene.spp;
        std::printf("[raycast]   worst excess at pixel (%zu,%zu) sample %zu: pipe d=%.9f ray d=%.9f grad=%.3g draw=%d\n",
                    i / spp % scene.width, i / spp / scene.width, i % spp, decode_depth(fmt, r.depth[i]), ray[i].d,
                    ray[i].grad, ray[i].draw);
    }
    if (first_mismatch != SIZE_MAX) {
        const size_t i = first_mismatch, spp = cfg.scene.spp;
        std::printf("[raycast]   first clean mismatch at pixel (%zu,%zu) sample %zu: pipe %s d=%.9f, ray %s d=%.9f draw=%d\n",
                    i / spp % scene.width, i / spp / scene.width, i % spp, r.depth[i] != clearw ? "hit" : "miss",
                    decode_depth(fmt, r.depth[i]), ray[i].tri >= 0 ? "hit" : "miss", ray[i].d, ray[i].draw);
    }
    EXPECT_GT(pipe_hits, ray.size() / 10) << "scene mostly empty: check vacuous";
    EXPECT_GE(agree_pct, kAgreeMinPct);
    EXPECT_GE(clean_pct, kCleanMinPct);
    EXPECT_EQ(clean_mismatch, 0u) << "pipeline and ray caster see different surfaces on clean samples";
    if (shows_problem) {
        EXPECT_GT(max_excess, kBeyondAllowanceMaxLsb) << "the scene no longer shows the problem";
        return;
    }
    EXPECT_LE(max_excess, kBeyondAllowanceMaxLsb);
    EXPECT_LE(max_moving_err, err_5d_bound(fmt));
}

bool exists(const std::string& p) { return std::ifstream(p).good(); }

void run_scene_file(const char* name, std::vector<DepthFunctionKind> kinds, std::vector<std::string> sets = {},
                    bool shows_problem = false) {
    const std::string path = std::string(STOCHZ_SOURCE_DIR) + "/scenes/" + name + ".json";
    if (!exists(path)) GTEST_SKIP() << path << " not present";
    Scene s = load_scene_file(path);
    run_and_compare(s, kinds, sets, shows_problem);
}

}  // namespace

TEST(RaycastReference, StaticBoxesSpheres) {
    Scene s = base_scene("static");
    populate(s);
    run_and_compare(s, {});
}

TEST(RaycastReference, StaticBoxesSpheresFloat32) {
    Scene s = base_scene("static");
    populate(s);
    run_and_compare(s, {}, {"depth.format=float32"});
}

TEST(RaycastReference, RigidTranslation) {
    Scene s = base_scene("translation");
    populate(s);
    translate_objects(s);
    run_and_compare(s, {DepthFunctionKind::Translation});
}

TEST(RaycastReference, RotatingObjects) {
    Scene s = base_scene("rotation");
    populate(s);
    rotate_objects(s);
    run_and_compare(s, {DepthFunctionKind::VertexMotion});
}

TEST(RaycastReference, Defocus8) {
    Scene s = base_scene("defocus");
    populate(s);
    set_lens(s, 0.12, 9.3);
    run_and_compare(s, {DepthFunctionKind::Defocus8});
}

TEST(RaycastReference, Defocus6) {
    Scene s = base_scene("defocus");
    populate(s);
    set_lens(s, 0.12, 9.3);
    run_and_compare(s, {DepthFunctionKind::Defocus6}, {"raster.defocus_coefficients=6"});
}

TEST(RaycastReference, MotionDefocus) {
    Scene s = base_scene("motion_defocus");
    populate(s);
    translate_objects(s);
    for (size_t i = 0; i < s.draws.size(); i += 2)
        if (s.draws[i].name != "ground") s.draws[i].model_close = s.draws[i].model_close * Rot(20, {0, 1, 0});
    set_lens(s, 0.1, 8.0);
    run_and_compare(s, {DepthFunctionKind::MotionDefocus});
}

TEST(RaycastReference, MovingCamera) {
    Scene s = base_scene("camera_motion");
    populate(s);
    s.camera.view_close = make_look_at({0.7, 3.3, 8.6}, {0.3, 0.8, 0.0}, {0.0, 1.0, 0.0});
    s.camera.moving = true;
    run_and_compare(s, {DepthFunctionKind::VertexMotion});
}

TEST(RaycastReference, RenderStatesWithMotion) {
    // API-order semantics: a box drawn with GREATER after the scene, a sphere
    // with LESS_EQUAL and no depth write, a double-sided ground and a
    // front-culled box (its inside faces show).
    Scene s = base_scene("render_states");
    populate(s);
    translate_objects(s);
    s.draws[0].state.cull = CullMode::None;
    s.draws[2].state.cull = CullMode::Front;
    s.draws[4].state.compare = CompareFunc::LessEqual;
    s.draws[4].state.depth_write = false;
    RenderState g;
    g.compare = CompareFunc::Greater;
    add(s, procedural::make_box({1.0, 1.0, 1.0}), T(0.2, 1.0, 0.4) * glm::scale(glm::dmat4(1.0), glm::dvec3(2.0, 0.8, 0.8)), "greater", g);
    run_and_compare(s, {DepthFunctionKind::Translation});
}

// Scenes of the scene library (scenes/*.json), at a quarter of their 960x540;
// skipped while a file is absent.
const std::vector<std::string> kQuarter = {"scene.width=240", "scene.height=135"};
TEST(RaycastReference, ChessMotionScene) {
    run_scene_file("chess_motion", {DepthFunctionKind::Translation, DepthFunctionKind::VertexMotion}, kQuarter);
}
TEST(RaycastReference, ChessDefocusScene) { run_scene_file("chess_defocus", {DepthFunctionKind::Defocus8}, kQuarter); }
TEST(RaycastReference, ChessMotionDefocusScene) {
    run_scene_file("chess_motion_defocus", {DepthFunctionKind::MotionDefocus}, kQuarter);
}
TEST(RaycastReference, CameraMotionScene) { run_scene_file("camera_motion", {DepthFunctionKind::VertexMotion}, kQuarter); }
TEST(RaycastReference, SpheresMotionScene) { run_scene_file("spheres_motion", {DepthFunctionKind::Translation}, kQuarter); }
TEST(RaycastReference, SkinnedMotionScene) { run_scene_file("skinned_motion", {DepthFunctionKind::VertexMotion}, kQuarter); }

// Small, dense, moving meshes far from the screen origin (issue 15), at their own
// 640x360: a bending, twisting skinned tube of sub-pixel triangles among small
// moving spheres, without and with a lens. Paper III's screen-form descriptors,
// which these scenes are made to trouble, must exceed the allowance there.
TEST(RaycastReference, SkinnedFarScene) {
    run_scene_file("skinned_far", {DepthFunctionKind::Translation, DepthFunctionKind::VertexMotion});
}
TEST(RaycastReference, SkinnedFarDefocusScene) {
    run_scene_file("skinned_far_defocus", {DepthFunctionKind::Defocus8, DepthFunctionKind::MotionDefocus});
}
TEST(RaycastReference, SkinnedFarSceneScreenDescriptorsShowTheProblem) {
    run_scene_file("skinned_far", {DepthFunctionKind::Translation, DepthFunctionKind::VertexMotion},
                   {"raster.descriptor_origin=screen"}, true);
}

// Formats: unorm16 (rounding-limited) and complementary float (set up on 1 - d).
TEST(RaycastReference, RotatingObjectsComplementary) {
    Scene s = base_scene("rotation");
    populate(s);
    rotate_objects(s);
    run_and_compare(s, {DepthFunctionKind::VertexMotion}, {"depth.format=float32_complementary"});
}
TEST(RaycastReference, MotionDefocusUnorm16) {
    Scene s = base_scene("motion_defocus");
    populate(s);
    translate_objects(s);
    set_lens(s, 0.1, 8.0);
    run_and_compare(s, {DepthFunctionKind::MotionDefocus}, {"depth.format=unorm16"});
}
TEST(RaycastReference, MotionDefocusSpp16) {
    Scene s = base_scene("motion_defocus");
    populate(s);
    translate_objects(s);
    rotate_objects(s);
    set_lens(s, 0.1, 8.0);
    run_and_compare(s, {DepthFunctionKind::MotionDefocus}, {"scene.spp=16", "depth.format=float32"});
}

// Descriptors re-based on the fixed 8x8-pixel grid (raster.descriptor_origin=grid8).
TEST(RaycastReference, Defocus8Grid8) {
    Scene s = base_scene("defocus_grid8");
    populate(s);
    set_lens(s, 0.12, 9.3);
    run_and_compare(s, {DepthFunctionKind::Defocus8}, {"raster.descriptor_origin=grid8"});
}
TEST(RaycastReference, ChessMotionSceneGrid8) {
    run_scene_file("chess_motion", {DepthFunctionKind::Translation, DepthFunctionKind::VertexMotion},
                   {"scene.width=240", "scene.height=135", "raster.descriptor_origin=grid8"});
}
