// The command line as users script it (CONTRACT.md): outputs, invariance of
// depth_buffer.hash under architecture options, timing that responds to
// latency, and exit code 2 with one clear line for every kind of bad input.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "testbench/system/cli_util.h"

using namespace stochz_test;
namespace fs = std::filesystem;

namespace {
CliRun run_default(const std::string& extra, const std::string& scene = "default.json") {
    std::string out = temp_dir("run");
    CliRun r = run_cli("run --quiet --scene " + quote(scene_path(scene)) + " --out " + out + " " + extra, out);
    fs::remove_all(out);
    return r;
}
}  // namespace

TEST(Cli, RunWritesEveryContractOutput) {
    std::string out = temp_dir("outputs");
    CliRun r = run_cli("run --out " + out + " --images --dump triangles,samples", out);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("memory traffic"), std::string::npos) << r.out;  // the human summary
    for (const char* f : {"stats.json", "depth.bin", "depth.json", "images/depth.png", "images/hiz_culled.png",
                          "triangles.bin", "triangles.json", "samples.bin"})
        EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
    const auto& s = r.stats;
    for (const char* k : {"/schema", "/scene/name", "/scene/triangles", "/scene/width", "/scene/height", "/scene/spp",
                          "/scene/effects/motion", "/scene/effects/defocus", "/config", "/frame/simulated_ns",
                          "/frame/wall_s", "/raster/triangles_in", "/raster/triangles_culled", "/raster/tiles_out",
                          "/raster/samples_covered", "/hiz/algorithm", "/hiz/tiles_tested", "/hiz/tiles_culled",
                          "/hiz/tiles_passed", "/hiz/tiles_ambiguous", "/hiz/culled_16", "/ztest/samples_tested",
                          "/ztest/samples_passed", "/codec/name", "/codec/placement", "/codec/compress_calls",
                          "/codec/decompress_calls", "/cache/depth/hits", "/cache/depth/misses",
                          "/cache/depth/evictions", "/cache/hiz/hits", "/cache/hiz/misses", "/cache/hiz/evictions",
                          "/cache/tile_table/hits", "/cache/tile_table/misses", "/cache/tile_table/evictions",
                          "/memory/bytes/depth_read", "/memory/bytes/depth_write", "/memory/bytes/hiz_read",
                          "/memory/bytes/hiz_write", "/memory/bytes/tile_table_read", "/memory/bytes/tile_table_write",
                          "/memory/bytes/total", "/memory/transactions", "/depth_buffer/format", "/depth_buffer/hash"})
        EXPECT_TRUE(s.contains(nlohmann::json::json_pointer(k))) << k;
    EXPECT_EQ(s["schema"], 1);
    EXPECT_EQ(s["config"]["hiz"]["algorithm"], "forward");
    const int W = s["scene"]["width"], H = s["scene"]["height"], S = s["scene"]["spp"];
    EXPECT_EQ(fs::file_size(out + "/depth.bin"), size_t(W) * H * S * 4);
    EXPECT_EQ(fs::file_size(out + "/samples.bin"), size_t(W) * H * S * 20);
    auto tj = nlohmann::json::parse(slurp(out + "/triangles.json"));
    EXPECT_EQ(fs::file_size(out + "/triangles.bin"), size_t(tj["count"].get<size_t>()) * 128);
    EXPECT_EQ(tj["count"], s["raster"]["triangles_in"]);
    // Sum of the per-stream bytes is the total; the bus moved whole 64-byte transactions.
    const auto& b = s["memory"]["bytes"];
    uint64_t sum = b["depth_read"].get<uint64_t>() + b["depth_write"].get<uint64_t>() + b["hiz_read"].get<uint64_t>() +
                   b["hiz_write"].get<uint64_t>() + b["tile_table_read"].get<uint64_t>() + b["tile_table_write"].get<uint64_t>();
    EXPECT_EQ(sum, b["total"].get<uint64_t>());
    EXPECT_EQ(s["memory"]["transactions"].get<uint64_t>() * 64, sum);
    EXPECT_GT(s["frame"]["simulated_ns"].get<double>(), 0.0);
    fs::remove_all(out);
}

TEST(Cli, HashIsInvariantUnderArchitectureOptions) {
    std::set<std::string> hashes;
    std::string base = run_default("").stats["depth_buffer"]["hash"];
    const char* variants[] = {
        "--set hiz.algorithm=none",
        "--preset no_hiz",
        "--set cache.depth.size_kb=1",
        "--set cache.depth.size_kb=4 --set cache.depth.ways=1",
        "--set cache.depth.size_kb=256 --set cache.depth.ways=0",
        "--set cache.hiz.size_kb=1 --set cache.tile_table.size_kb=1",
        "--set raster.tile_width=4 --set raster.tile_height=4",
        "--set raster.tile_width=16 --set raster.tile_height=8",
        "--set raster.tile_width=2 --set raster.tile_height=2",
        "--set cache.depth.line_bytes=128",
        "--set cache.depth.line_bytes=256 --set cache.hiz.line_bytes=128 --set memory.transaction_bytes=32",
        "--set memory.transaction_bytes=16",
        "--set memory.model=ddr4_2400",
        "--set memory.model=hbm2 --set memory.channels=8 --set memory.page_policy=closed",
        "--set memory.latency_ns=0",
        "--set memory.latency_ns=1000 --set memory.bytes_per_cycle=4",
        "--set timing.mode=functional",
        "--set timing.quantum_ns=10",
        "--set ztest.tiles_in_flight=1 --set ztest.fifo_depth=1 --set raster.fifo_depth=1",
        "--set ztest.tiles_in_flight=64 --set raster.samples_per_cycle=1",
        "--preset paper3_raw_baseline",
        "--preset paper3_4spp_16x16x1",
        "--set hiz.algorithm=zmask",
        "--preset paper4_zmask",
        "--set hiz.algorithm=instant_feedback",
        "--set hiz.algorithm=oracle",
        "--set hiz.algorithm=feedback --set hiz.feedback_latency_ns=3000",
        "--set hiz.algorithm=zmask --set hiz.zmask_layers=4 --set hiz.zmask_samples=16",
        "--set raster.tile_samples=1 --set raster.tile_height=4",
        "--set raster.tile_samples=2 --set raster.tile_split=lens",
    };
    for (const char* v : variants) {
        CliRun r = run_default(v);
        ASSERT_EQ(r.rc, 0) << v << ": " << r.err;
        EXPECT_EQ(r.stats["depth_buffer"]["hash"], base) << v;
    }
}

TEST(Cli, SimulatedTimeRespondsToMemoryLatencyAndBandwidth) {
    auto t = [](const std::string& sets) {
        CliRun r = run_default(sets);
        EXPECT_EQ(r.rc, 0) << r.err;
        return r.stats["frame"]["simulated_ns"].get<double>();
    };
    double fast = t("--set memory.latency_ns=10"), mid = t("--set memory.latency_ns=100"),
           slow = t("--set memory.latency_ns=1000");
    EXPECT_LT(fast, mid);
    EXPECT_LT(mid, slow);
    double wide = t("--set memory.bytes_per_cycle=64"), narrow = t("--set memory.bytes_per_cycle=2");
    EXPECT_LT(wide, narrow);
    EXPECT_EQ(t("--set timing.mode=functional"), 0.0);
    // Requests never reach back before the global time, so the quantum changes wall time only.
    EXPECT_EQ(t("--set timing.quantum_ns=10"), t("--set timing.quantum_ns=100000"));
    // Byte counts do not depend on timing.
    CliRun a = run_default("--set memory.latency_ns=10"), b = run_default("--set memory.latency_ns=1000");
    EXPECT_EQ(a.stats["memory"]["bytes"], b.stats["memory"]["bytes"]);
}

TEST(Cli, HiZReducesDepthTraffic) {
    CliRun on = run_default("", "large_terrain.json");
    EXPECT_TRUE(on.err.empty()) << "stderr is not a terminal: no progress lines expected: " << on.err;
    CliRun off = run_default("--set hiz.algorithm=none", "large_terrain.json");
    ASSERT_EQ(on.rc, 0);
    ASSERT_EQ(off.rc, 0);
    EXPECT_GT(on.stats["hiz"]["tiles_culled"].get<uint64_t>(), 0u);
    EXPECT_LT(on.stats["memory"]["bytes"]["depth_read"].get<uint64_t>(),
              off.stats["memory"]["bytes"]["depth_read"].get<uint64_t>());
    EXPECT_LT(on.stats["ztest"]["samples_tested"].get<uint64_t>(), off.stats["ztest"]["samples_tested"].get<uint64_t>());
    EXPECT_EQ(on.stats["depth_buffer"]["hash"], off.stats["depth_buffer"]["hash"]);
}

TEST(Cli, PresetsVersionValidate) {
    CliRun p = run_cli("presets");
    EXPECT_EQ(p.rc, 0);
    EXPECT_NE(p.out.find("default\t"), std::string::npos);
    EXPECT_NE(p.out.find("no_hiz\t"), std::string::npos);
    CliRun v = run_cli("--version");
    EXPECT_EQ(v.rc, 0);
    EXPECT_EQ(v.out.rfind("stochz ", 0), 0u);
    EXPECT_TRUE(v.err.empty()) << v.err;  // no SystemC banner
    CliRun ok = run_cli("validate --scene " + quote(scene_path("engine.json")));
    EXPECT_EQ(ok.rc, 0) << ok.err;
    EXPECT_NE(ok.out.find("ok:"), std::string::npos);
}

// ---- bad input: exit 2, one line naming the file and field, nothing left in --out ----

namespace {
void expect_bad(const std::string& args, const std::string& must_mention) {
    std::string out = temp_dir("bad");
    CliRun r = run_cli(args + " --out " + out, out);
    EXPECT_EQ(r.rc, 2) << args << "\nstderr: " << r.err;
    ASSERT_FALSE(r.err.empty()) << args;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
    EXPECT_NE(r.err.find(must_mention), std::string::npos) << "stderr does not name " << must_mention << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "output left behind for " << args;
    EXPECT_FALSE(fs::exists(out + ".partial-")) << args;
    fs::remove_all(out);
}
std::string bad(const std::string& f) { return quote(std::string(STOCHZ_SOURCE_DIR) + "/testbench/data/bad/" + f); }
}  // namespace

TEST(CliBadInput, MissingFiles) {
    expect_bad("run --scene /nonexistent/scene.json", "/nonexistent/scene.json");
    expect_bad("run --scene /nonexistent/model.glb", "/nonexistent/model.glb");
    expect_bad("run --config /nonexistent/cfg.json", "/nonexistent/cfg.json");
    expect_bad("run --scene " + bad("scene_missing_gltf.json"), "scene_missing_gltf.json");
}

TEST(CliBadInput, MalformedGltf) {
    for (const char* f : {"index_out_of_range.gltf", "wrong_type_count.gltf", "wrong_type_primitives.gltf",
                          "missing_bin.gltf", "nan_position.gltf", "inf_position.gltf", "node_cycle.gltf",
                          "truncated.glb", "not_json.gltf", "bufferview_exceeds_buffer.gltf", "position_vec2.gltf",
                          "negative_index.gltf", "glb_bin_too_short.glb"})
        expect_bad("run --scene " + bad(f), f);
}

TEST(CliBadInput, MalformedGltfFromDebianTestModels) {
    // Real broken files shipped by assimp-testmodels (installed by scripts/install-deps.sh).
    const std::string d = "/usr/share/assimp/models/glTF2/";
    if (!fs::exists(d)) GTEST_SKIP() << "assimp-testmodels not installed";
    for (const char* f : {"IndexOutOfRange/IndexOutOfRange.gltf", "MissingBin/BoxTextured.gltf",
                          "wrongTypes/badArray.gltf", "wrongTypes/badNumber.gltf",
                          "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "RecursiveNodes/RecursiveNodes.gltf"}) {
        std::string p = d + f;
        expect_bad("run --scene " + quote(p), fs::path(p).filename().string());
    }
}

TEST(CliBadInput, MalformedSceneJson) {
    for (const char* f : {"scene_unknown_key.json", "scene_width_zero.json", "scene_bad_compare.json",
                          "scene_not_json.json", "scene_width_string.json", "scene_camera_znear_zero.json"})
        expect_bad("run --scene " + bad(f), f);
}

TEST(CliBadInput, BadConfigValues) {
    expect_bad("run --set hiz.algorithm=bogus", "hiz.algorithm");
    expect_bad("run --set hiz.algorithm=feedback --set hiz.feedback_latency_ns=-5", "hiz.feedback_latency_ns");
    expect_bad("run --set hiz.algorithm=zmask --set hiz.zmask_samples=48", "hiz.zmask_samples");
    expect_bad("run --set hiz.algorithm=zmask --set hiz.zmask_layers=5", "hiz.zmask_layers");
    expect_bad("run --set codec.name=zfp", "codec.name");
    expect_bad("run --set timing.mode=cycle", "timing.mode");
    expect_bad("run --set cache.depth.size_kb=0", "cache.depth.size_kb");
    expect_bad("run --set cache.depth.size_kb=-4", "cache.depth.size_kb");
    expect_bad("run --set cache.depth.size_kb=big", "cache.depth.size_kb");
    expect_bad("run --set memory.latency_ns=-1", "memory.latency_ns");
    expect_bad("run --set memory.bytes_per_cycle=0", "memory.bytes_per_cycle");
    expect_bad("run --set memory.model=sdram", "memory.model");
    expect_bad("run --set memory.channels=0", "memory.channels");
    expect_bad("run --set raster.tile_width=3", "raster.tile_width");
    expect_bad("run --set raster.tile_width=64 --set raster.tile_height=64", "raster.tile_width");
    expect_bad("run --set scene.spp=3", "scene.spp");
    expect_bad("run --set scene.spp=32", "scene.spp");
    expect_bad("run --set depth.format=d32", "depth.format");
    expect_bad("run --set timing.quantum_ns=0", "timing.quantum_ns");
    expect_bad("run --set cache.depth.ways=3", "cache.depth.ways");
    expect_bad("run --set cache.depth.line_bytes=96", "cache.depth.line_bytes");
    expect_bad("run --set raster.tile_samples=3", "raster.tile_samples");
    expect_bad("run --set raster.tile_samples=8", "raster.tile_samples");  // > spp 4
    expect_bad("run --set raster.tile_split=diagonal", "raster.tile_split");
    expect_bad("run --set memory.transaction_bytes=48", "memory.transaction_bytes");
}

TEST(CliBadInput, UnknownPathsAndOptions) {
    expect_bad("run --set hiz.algoritm=forward", "hiz.algoritm");
    expect_bad("run --set cache.l2.size_kb=4", "cache.l2");
    expect_bad("run --set nothing", "nothing");
    expect_bad("run --set cache=4", "cache");
    expect_bad("run --preset paper9", "paper9");
    expect_bad("run --frobnicate", "--frobnicate");
    expect_bad("run --trace gtkwave", "--trace");
    expect_bad("run --trace perfetto --set timing.mode=functional", "--trace");
    expect_bad("run --dump everything", "--dump");
    expect_bad("frobnicate", "frobnicate");
    std::string cfg = temp_dir("cfg") + ".json";
    { std::ofstream(cfg) << R"({"hiz": {"algorithm": "forward"}, "cache": {"depth": {"size_kb": 8, "colour": 1}}})"; }
    expect_bad("run --config " + cfg, "cache.depth.colour");
    { std::ofstream(cfg) << R"({"hiz": {"algorithm": 5}})"; }
    expect_bad("run --config " + cfg, "hiz.algorithm");
    { std::ofstream(cfg) << R"({"hiz": )"; }
    expect_bad("run --config " + cfg, cfg);
    fs::remove(cfg);
}

TEST(Cli, StochasticHashIsInvariantUnderArchitectureOptions) {
    const std::string small = " --set scene.width=240 --set scene.height=136";
    CliRun base = run_default(small, "chess_motion_defocus.json");
    ASSERT_EQ(base.rc, 0) << base.err;
    EXPECT_TRUE(base.stats["scene"]["effects"]["motion"].get<bool>());
    EXPECT_TRUE(base.stats["scene"]["effects"]["defocus"].get<bool>());
    EXPECT_GT(base.stats["raster"]["triangles_by_function"]["motion_defocus"].get<uint64_t>(), 0u);
    const char* variants[] = {
        "--set hiz.algorithm=none",
        "--set raster.tile_width=4 --set raster.tile_height=4",
        "--set raster.tile_samples=1 --set raster.tile_height=4",
        "--set raster.tile_samples=2 --set raster.tile_split=lens",
        "--set cache.depth.size_kb=2 --set cache.depth.line_bytes=128",
        "--set timing.mode=functional",
        "--set memory.latency_ns=500 --set memory.bytes_per_cycle=4",
    };
    for (const char* v : variants) {
        CliRun r = run_default(std::string(v) + small, "chess_motion_defocus.json");
        ASSERT_EQ(r.rc, 0) << v << ": " << r.err;
        EXPECT_EQ(r.stats["depth_buffer"]["hash"], base.stats["depth_buffer"]["hash"]) << v;
    }
}

TEST(Cli, ZeroMotionAndZeroApertureGiveTheStaticDepthBuffer) {
    // The default scene, described with a shutter, a close state equal to the
    // open one for every object and the camera, and a lens of zero aperture.
    auto scene = nlohmann::json::parse(slurp(scene_path("default.json")));
    scene["shutter"] = {{"open", 0.0}, {"close", 1.0 / 60.0}};
    scene["camera"]["close"] = {{"position", scene["camera"]["position"]}, {"target", scene["camera"]["target"]}};
    scene["camera"]["lens"] = {{"aperture_radius", 0.0}};
    for (auto& o : scene["objects"])
        o["motion"] = {{"transform_close", o.contains("transform") ? o["transform"] : nlohmann::json::object()}};
    std::string path = temp_dir("zero") + ".json";
    { std::ofstream(path) << scene.dump(1); }
    CliRun still = run_default("");
    std::string out = temp_dir("zero-out");
    CliRun zero = run_cli("run --quiet --scene " + quote(path) + " --out " + out, out);
    fs::remove_all(out);
    fs::remove(path);
    ASSERT_EQ(zero.rc, 0) << zero.err;
    EXPECT_FALSE(zero.stats["scene"]["effects"]["motion"].get<bool>());
    EXPECT_FALSE(zero.stats["scene"]["effects"]["defocus"].get<bool>());
    EXPECT_EQ(zero.stats["raster"]["triangles_by_function"]["static_plane"], still.stats["raster"]["triangles_by_function"]["static_plane"]);
    EXPECT_EQ(zero.stats["depth_buffer"]["hash"], still.stats["depth_buffer"]["hash"]);
}

// Complete events per block of a perfetto trace (lanes "block #2" folded into
// their block), and the end of the last one (us).
std::map<std::string, size_t> perfetto_events_per_block(const std::string& file, double& last_end) {
    auto t = nlohmann::json::parse(slurp(file));
    std::map<int, std::string> tracks;
    std::map<std::string, size_t> per_track;
    for (const auto& e : t["traceEvents"]) {
        if (e["ph"] == "M") {
            std::string n = e["args"]["name"];
            tracks[e["tid"].get<int>()] = n.substr(0, n.find(" #"));
            continue;
        }
        EXPECT_EQ(e["ph"], "X");
        EXPECT_GE(e["dur"].get<double>(), 0.0);
        ++per_track[tracks.at(e["tid"].get<int>())];
        last_end = std::max(last_end, e["ts"].get<double>() + e["dur"].get<double>());
    }
    return per_track;
}

TEST(Cli, PerfettoTraceHoldsEveryBlocksTimeline) {
    std::string out = temp_dir("trace");
    CliRun r = run_cli("run --quiet --trace perfetto --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    double last_end = 0;
    auto per_track = perfetto_events_per_block(out + "/trace.json", last_end);
    for (const char* b : {"stochz.rasterizer", "stochz.hiz", "stochz.depth_unit", "stochz.depth_cache", "memory_system.bus"})
        EXPECT_GT(per_track[b], 0u) << b;
    // As many rasterizer events as triangles, bus events as transactions (the
    // bus is the built-in MemorySystem's, bound to the pipeline "stochz").
    EXPECT_EQ(per_track["stochz.rasterizer"], r.stats["raster"]["triangles_in"].get<size_t>());
    EXPECT_EQ(per_track["memory_system.bus"], r.stats["memory"]["transactions"].get<size_t>());
    EXPECT_EQ(per_track["stochz.depth_unit"], r.stats["ztest"]["tiles"].get<size_t>());
    // Nothing ends after the frame.
    EXPECT_LE(last_end, r.stats["frame"]["simulated_ns"].get<double>() / 1e3 + 1e-6);
    fs::remove_all(out);
}

// In AT the timeline comes from the AT blocks: one bus event per transaction,
// one depth-stage event per tile, one HiZ-stage event per tested tile.
TEST(Cli, PerfettoTraceInApproximatelyTimedMode) {
    std::string out = temp_dir("trace_at");
    CliRun r = run_cli("run --quiet --trace perfetto --set timing.mode=at --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    double last_end = 0;
    auto per_track = perfetto_events_per_block(out + "/trace.json", last_end);
    EXPECT_EQ(per_track["stochz.rasterizer"], r.stats["raster"]["triangles_in"].get<size_t>());
    EXPECT_EQ(per_track["memory_system.at_bus"], r.stats["memory"]["transactions"].get<size_t>());
    EXPECT_EQ(per_track["stochz.at_depth"], r.stats["ztest"]["tiles"].get<size_t>());
    EXPECT_EQ(per_track["stochz.at_hiz"], r.stats["hiz"]["tiles_tested"].get<size_t>());
    EXPECT_GT(per_track["stochz.at_depth_cache"], 0u) << "misses";
    EXPECT_LE(last_end, r.stats["frame"]["simulated_ns"].get<double>() / 1e3 + 1e-6);
    fs::remove_all(out);
}

TEST(Cli, DramChannelsShortenABandwidthBoundFrame) {
    auto t = [](const std::string& sets) {
        CliRun r = run_default(sets);
        EXPECT_EQ(r.rc, 0) << r.err;
        return r.stats;
    };
    auto one = t("--set memory.model=ddr4_2400 --set memory.channels=1 --set memory.bytes_per_cycle=64");
    auto four = t("--set memory.model=ddr4_2400 --set memory.channels=4 --set memory.bytes_per_cycle=64");
    EXPECT_GT(one["memory"]["dram"]["row_hits"].get<uint64_t>(), 0u);
    EXPECT_LT(four["frame"]["simulated_ns"].get<double>(), one["frame"]["simulated_ns"].get<double>());
    EXPECT_EQ(four["memory"]["bytes"], one["memory"]["bytes"]);
    EXPECT_EQ(four["depth_buffer"]["hash"], one["depth_buffer"]["hash"]);
}

TEST(Cli, LatencyHistogramsAndBandwidthSeriesAddUp) {
    CliRun r = run_default("");
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto& m = r.stats["memory"];
    uint64_t hist_total = 0, series_total = 0;
    for (const char* s : {"depth", "hiz", "tile_table"}) {
        for (const char* d : {"_read", "_write"}) {
            const auto& h = m["latency"][std::string(s) + d];
            uint64_t n = 0;
            for (auto c : h["log2_ns_buckets"]) n += c.get<uint64_t>();
            EXPECT_EQ(n, h["count"].get<uint64_t>()) << s << d;
            hist_total += n;
        }
        for (auto b : m["series"][std::string(s) + "_bytes"]) series_total += b.get<uint64_t>();
    }
    EXPECT_EQ(hist_total, m["transactions"].get<uint64_t>());
    EXPECT_EQ(series_total, m["bytes"]["total"].get<uint64_t>());
    // Reads wait at least the memory latency (100 ns default): nothing in buckets below 64 ns.
    const auto& dr = m["latency"]["depth_read"]["log2_ns_buckets"];
    for (size_t b = 0; b < dr.size() && b <= 6; ++b) EXPECT_EQ(dr[b].get<uint64_t>(), 0u) << "bucket " << b;
    EXPECT_GE(m["latency"]["depth_read"]["mean_ns"].get<double>(), 100.0);
}

TEST(Cli, ZmaskCullsMoreThanForward) {
    CliRun fwd = run_default("", "large_terrain.json");
    CliRun zm = run_default("--set hiz.algorithm=zmask", "large_terrain.json");
    ASSERT_EQ(fwd.rc, 0);
    ASSERT_EQ(zm.rc, 0) << zm.err;
    EXPECT_GT(zm.stats["hiz"]["culled_16"].get<double>(), fwd.stats["hiz"]["culled_16"].get<double>());
    EXPECT_LT(zm.stats["ztest"]["samples_tested"].get<uint64_t>(), fwd.stats["ztest"]["samples_tested"].get<uint64_t>());
    EXPECT_EQ(zm.stats["depth_buffer"]["hash"], fwd.stats["depth_buffer"]["hash"]);
}

TEST(Cli, FeedbackCullsMoreAndLessWithDelay) {
    auto run = [](const std::string& sets) {
        CliRun r = run_default(sets, "large_terrain.json");
        EXPECT_EQ(r.rc, 0) << r.err;
        return r.stats;
    };
    auto fwd = run("");
    auto inst = run("--set hiz.algorithm=instant_feedback");
    auto late = run("--set hiz.algorithm=feedback --set hiz.feedback_latency_ns=1000000");
    double f = fwd["hiz"]["culled_16"], i = inst["hiz"]["culled_16"], l = late["hiz"]["culled_16"];
    EXPECT_GT(i, 2 * f);  // measured 9x on this scene
    EXPECT_LT(l, i);      // a millisecond of delay loses culling (Paper IV Fig. 7's trend)
    EXPECT_GE(l, f);
    EXPECT_LT(inst["memory"]["bytes"]["total"].get<uint64_t>(), fwd["memory"]["bytes"]["total"].get<uint64_t>());
    EXPECT_GT(late["hiz"]["feedback_pending_at_end"].get<uint64_t>(), 0u);
    EXPECT_EQ(inst["depth_buffer"]["hash"], fwd["depth_buffer"]["hash"]);
    EXPECT_EQ(late["depth_buffer"]["hash"], fwd["depth_buffer"]["hash"]);
    // ORACLE is the upper bound of every algorithm.
    auto oracle = run("--set hiz.algorithm=oracle");
    auto zmask = run("--set hiz.algorithm=zmask");
    double o = oracle["hiz"]["culled_16"];
    EXPECT_GE(o, i);
    EXPECT_GE(o, zmask["hiz"]["culled_16"].get<double>());
    EXPECT_GE(o, f);
    EXPECT_EQ(oracle["depth_buffer"]["hash"], fwd["depth_buffer"]["hash"]);
}
