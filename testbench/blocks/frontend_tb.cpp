// Block testbench of GeometryFrontEnd (tlm/frontend.h): a small Scene built
// here -> GeometryFrontEnd -> TriangleSink.
//   triangles arrive in API order with ids 0, 1, 2, ...; count and contents
//     equal transform_and_clip_scene() of the same scene
//   a triangle crossing the near plane arrives clipped (two triangles, every
//     vertex 0 <= z <= w); one wholly behind the camera never arrives
//   each triangle arrives cycles_per_triangle after the previous one was
//     accepted (so inter-arrival >= cycles_per_triangle), also across
//     quantum syncs; on_frame_end is called once, with the last accept time
//   functional mode: everything at time zero
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <vector>

#include "rtl_models/frontend_core.h"
#include "testbench/blocks/tb_util.h"
#include "tlm/frontend.h"

using namespace stochz;
using namespace stochz::tb;
using namespace sc_core;

namespace {

Scene small_scene() {
    Scene s;
    s.name = "frontend_tb";
    s.source = "<test>";
    s.width = 64;
    s.height = 48;
    s.camera.znear = 0.5;
    s.camera.zfar = 50.0;
    s.camera.yfov_rad = 0.8;
    s.camera.view = make_look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
    s.camera.proj = make_perspective_d3d(0.8, 64.0 / 48.0, 0.5, 50.0);
    auto a = std::make_shared<Mesh>();
    a->name = "front";
    a->positions = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0},           // facing the camera
                    {-2, 0.5, -1}, {-0.5, 0.5, -1}, {-1.2, 1.8, -1},
                    {0.5, -1.5, 0.5}, {2, -1.5, 0.5}, {1.2, 0, 0.5}};
    a->indices = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    auto b = std::make_shared<Mesh>();
    b->name = "near";
    // One triangle reaching behind the eye (z = 7 > 5): crosses the near
    // plane (world z = 4.5). One wholly behind the camera.
    b->positions = {{-1, -1, 0}, {1, -1, 0}, {0, -1, 7}, {-1, -1, 6}, {1, -1, 6}, {0, 1, 6}};
    b->indices = {0, 1, 2, 3, 4, 5};
    Draw d0;
    d0.mesh = a;
    d0.name = "a";
    Draw d1;
    d1.mesh = b;
    d1.name = "b";
    d1.state.cull = CullMode::None;
    Draw d2;
    d2.mesh = a;
    d2.name = "a_moved";
    d2.model = glm::dmat4(1.0);
    d2.model[3] = glm::dvec4(0.3, 0.2, -0.5, 1.0);  // translation
    d2.state.compare = CompareFunc::LessEqual;
    s.draws = {d0, d1, d2};
    return s;
}

struct FrontBench : sc_module {
    Scene scene;
    GeometryFrontEnd fe;
    TriangleSink sink{"sink"};
    FrontBench(sc_module_name n, const Scene& s, const Config& cfg) : sc_module(n), scene(s), fe("frontend", scene, cfg) {
        fe.triangles_out.bind(sink.in);
    }
};

bool same(const ClipTriangle& a, const ClipTriangle& b) {
    for (int i = 0; i < 3; ++i)
        if (std::memcmp(&a.open[i], &b.open[i], sizeof(glm::vec4)) ||
            std::memcmp(&a.close[i], &b.close[i], sizeof(glm::vec4)))
            return false;
    return a.draw == b.draw && a.flags == b.flags;
}

}  // namespace

TEST(GeometryFrontEndTb, ApiOrderClippingAndPacing) {
    Config cfg;
    cfg.timing.mode = "lt";
    cfg.timing.clock_mhz = 1000.0;
    cfg.timing.quantum_ns = 10.0;  // forces several quantum syncs
    cfg.frontend.cycles_per_triangle = 3;
    const sc_time per = ns(3);
    const Scene scene = small_scene();
    FrontEndStats rst;
    const std::vector<ClipTriangle> ref = transform_and_clip_scene(scene, rst);

    auto b = std::make_unique<FrontBench>("bench", scene, cfg);
    b->sink.accept_at = [](size_t k, const sc_time& arrival) { return k % 3 == 2 ? arrival + ns(7) : arrival; };
    int end_calls = 0;
    sc_time end_at;
    b->fe.on_frame_end = [&](const sc_time& at) {
        ++end_calls;
        end_at = at;
        return at + ns(123);
    };
    std::vector<ClipTriangle> kept;
    b->fe.keep_triangles(&kept);
    sc_start();

    const auto& got = b->sink.got;
    ASSERT_EQ(got.size(), ref.size());
    ASSERT_EQ(rst.clip.clipped, 1u);
    ASSERT_EQ(rst.clip.trivially_rejected, 1u);
    ASSERT_EQ(ref.size(), 3u + 2u + 3u);  // the crossing triangle became two, the one behind vanished
    uint32_t near_tris = 0;
    for (size_t k = 0; k < got.size(); ++k) {
        SCOPED_TRACE("triangle " + std::to_string(k));
        EXPECT_EQ(got[k].txn.id, uint32_t(k));
        EXPECT_TRUE(same(got[k].txn.tri, ref[k]));
        EXPECT_TRUE(same(kept[k], ref[k]));
        if (k) {
            EXPECT_GE(got[k].txn.tri.draw, got[k - 1].txn.tri.draw);
        }
        EXPECT_EQ(got[k].txn.tri.flags, scene.draws[got[k].txn.tri.draw].state.flags());
        if (got[k].txn.tri.draw == 1) {
            ++near_tris;
            for (int i = 0; i < 3; ++i) {
                const glm::vec4& v = got[k].txn.tri.open[i];
                EXPECT_GE(v.z, 0.0f) << "vertex " << i << " in front of the near plane";
                EXPECT_LE(v.z, v.w) << "vertex " << i;
                EXPECT_GT(v.w, 0.0f) << "vertex " << i;
            }
        }
        // Pacing: cycles_per_triangle after the previous accept.
        const sc_time expect = (k ? got[k - 1].accepted : SC_ZERO_TIME) + per;
        EXPECT_EQ(got[k].arrival, expect) << str(got[k].arrival) << " vs " << str(expect);
        if (k) {
            EXPECT_GE(got[k].arrival - got[k - 1].arrival, per);
        }
    }
    EXPECT_EQ(near_tris, 2u);
    EXPECT_EQ(kept.size(), ref.size());
    EXPECT_EQ(end_calls, 1);
    EXPECT_EQ(end_at, got.back().accepted);
    EXPECT_EQ(b->fe.frame_end(), got.back().accepted + ns(123));
    nlohmann::json st;
    b->fe.report(st);
    EXPECT_EQ(st["frontend.triangles_sent"], ref.size());
    EXPECT_EQ(st["frontend.clip.clipped"], 1);
    EXPECT_EQ(st["frontend.clip.trivially_rejected"], 1);
    EXPECT_GE(st["frontend.quantum_syncs"].get<int>(), 2);
}

TEST(GeometryFrontEndTb, FunctionalModeTakesNoTime) {
    Config cfg;
    cfg.timing.mode = "functional";
    cfg.frontend.cycles_per_triangle = 5;
    const Scene scene = small_scene();
    FrontEndStats rst;
    const size_t n = transform_and_clip_scene(scene, rst).size();
    auto b = std::make_unique<FrontBench>("bench", scene, cfg);
    int end_calls = 0;
    sc_time end_at = ns(1);
    b->fe.on_frame_end = [&](const sc_time& at) {
        ++end_calls;
        end_at = at;
        return at;
    };
    sc_start();
    ASSERT_EQ(b->sink.got.size(), n);
    for (size_t k = 0; k < n; ++k) {
        EXPECT_EQ(b->sink.got[k].txn.id, uint32_t(k));
        EXPECT_EQ(b->sink.got[k].arrival, SC_ZERO_TIME);
    }
    EXPECT_EQ(end_calls, 1);
    EXPECT_EQ(end_at, SC_ZERO_TIME);
    EXPECT_EQ(sc_time_stamp(), SC_ZERO_TIME);
}
