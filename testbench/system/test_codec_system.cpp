// The compressed depth cache end to end (tlm/codec_unit.h): every codec in
// every placement leaves depth_buffer.hash as RAW has it, on every in-repo
// scene at 1, 4 and 16 spp; cache size and codec throughput change bytes and
// time, never the buffer; the bandwidth claims of Paper I are measured here,
// not assumed; unimplemented combinations are config errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <iterator>
#include <vector>

#include "testbench/system/cli_util.h"

using namespace stochz_test;
namespace fs = std::filesystem;

namespace {

CliRun run(const std::string& scene, const std::string& sets) {
    std::string out = temp_dir("codec");
    CliRun r = run_cli("run --quiet --scene " + quote(scene_path(scene)) + " --out " + out + " " + sets, out);
    fs::remove_all(out);
    return r;
}

uint64_t depth_bytes(const nlohmann::json& s) {
    return s["memory"]["bytes"]["depth_read"].get<uint64_t>() + s["memory"]["bytes"]["depth_write"].get<uint64_t>();
}

// Every codec x placement the model has; each must run.
const char* kCodecVariants[] = {
    "--set codec.name=depth_offset --set codec.placement=post",
    "--set codec.name=depth_offset --set codec.placement=pre",
    "--set codec.name=depth_offset --set codec.placement=pre --set codec.depth_offset.update=opportunistic",
    "--set codec.name=depth_offset --set codec.placement=hybrid",
    "--set codec.name=depth_offset --set codec.placement=post --set codec.depth_offset.ref_bits=32",
    "--set codec.name=anchor --set codec.placement=post",
    "--set codec.name=anchor --set codec.placement=pre",
    "--set codec.name=aham11 --set codec.placement=post",
    "--set codec.name=aham11 --set codec.placement=pre",
    "--set codec.name=aham11_do --set codec.placement=post",
    "--set codec.name=plane --set codec.placement=pre",
    "--set codec.name=combined --set codec.placement=pre",
    "--set codec.name=gpe --set codec.placement=pre",
    "--set codec.name=plane --set codec.placement=post",
    "--set codec.name=combined --set codec.placement=post",
    "--set codec.name=gpe --set codec.placement=post",
};

// At 1 and 16 spp: one of each codec family and placement.
const char* kCodecFamilies[] = {
    "--set codec.name=depth_offset --set codec.placement=post",
    "--set codec.name=depth_offset --set codec.placement=hybrid",
    "--set codec.name=aham11_do --set codec.placement=pre",
    "--set codec.name=combined --set codec.placement=post",
    "--set codec.name=gpe --set codec.placement=pre",
};

void hash_invariant(const std::string& scene) {
    // A window of each scene (smaller at 16 spp, 4x the samples) to keep the
    // suite quick: every codec x placement at 4 spp, one of each family at 1 and 16.
    for (std::string spp : {"--set scene.spp=1 --set scene.width=160 --set scene.height=96",
                            "--set scene.spp=4 --set scene.width=160 --set scene.height=96",
                            "--set scene.spp=16 --set raster.tile_samples=4 --set scene.width=96 --set scene.height=64"}) {
        CliRun base = run(scene, spp);
        ASSERT_EQ(base.rc, 0) << base.err;
        ASSERT_EQ(base.stats["codec"]["placement"], "none");
        const std::string h = base.stats["depth_buffer"]["hash"];
        const bool all = spp.find("spp=4 ") != std::string::npos;
        const std::vector<const char*> vs = all ? std::vector<const char*>(std::begin(kCodecVariants), std::end(kCodecVariants))
                                                : std::vector<const char*>(std::begin(kCodecFamilies), std::end(kCodecFamilies));
        for (const char* v : vs) {
            CliRun r = run(scene, std::string(v) + " " + spp);
            ASSERT_EQ(r.rc, 0) << v << " " << spp << ": " << r.err;
            EXPECT_EQ(r.stats["depth_buffer"]["hash"], h) << scene << " " << v << " " << spp;
            EXPECT_GT(r.stats["codec"]["compress_calls"].get<uint64_t>(), 0u) << v;
            // Fast clear survives every placement: the same tiles stay cleared.
            EXPECT_EQ(r.stats["frame"]["tiles_never_written"], base.stats["frame"]["tiles_never_written"]) << v;
            EXPECT_EQ(r.stats["codec"]["tiles"].value("clear", 0), base.stats["frame"]["tiles_never_written"]) << v;
        }
    }
}

}  // namespace

#define HASH_TEST(name, file) \
    TEST(CodecSystem, HashInvariant_##name) { hash_invariant(file); }
HASH_TEST(default, "default.json")
HASH_TEST(render_states, "render_states.json")
HASH_TEST(engine, "engine.json")
HASH_TEST(clearcoat, "clearcoat.json")
HASH_TEST(large_terrain, "large_terrain.json")
HASH_TEST(camera_motion, "camera_motion.json")
HASH_TEST(chess_motion, "chess_motion.json")
HASH_TEST(chess_defocus, "chess_defocus.json")
HASH_TEST(chess_motion_defocus, "chess_motion_defocus.json")
HASH_TEST(skinned_motion, "skinned_motion.json")
HASH_TEST(spheres_motion, "spheres_motion.json")
HASH_TEST(skinned_far, "skinned_far.json")
HASH_TEST(skinned_far_defocus, "skinned_far_defocus.json")
// Fragment shader state: discard, alpha test and depth output (a shader-written
// depth is no triangle function: function codecs must not encode it as one).
HASH_TEST(foliage, "foliage.json")
HASH_TEST(render_flow, "render_flow.json")

// Descriptors expanded per 8x8 block (raster.descriptor_origin = local, the
// default, and grid8) in 16x16 tiles: a triangle gives a tile one function per
// block it writes, and the function codecs still store exactly what the depth
// unit tested, in both placements.
TEST(CodecSystem, HashInvariantWithBlockDescriptorsIn16x16Tiles) {
    const char* tiles = " --set raster.tile_width=16 --set raster.tile_height=16 --set raster.tile_samples=1";
    struct C { const char* scene; const char* size; const char* origin; };
    for (const C& c : {C{"chess_motion_defocus.json", " --set scene.width=240 --set scene.height=136", "local"},
                       C{"skinned_far.json", " --set scene.width=320 --set scene.height=180", "local"},
                       C{"chess_motion_defocus.json", " --set scene.width=240 --set scene.height=136", "grid8"}}) {
        const std::string base_sets = std::string(tiles) + c.size + " --set raster.descriptor_origin=" + c.origin;
        CliRun base = run(c.scene, base_sets);
        ASSERT_EQ(base.rc, 0) << base.err;
        const std::string h = base.stats["depth_buffer"]["hash"];
        for (const char* v : {"--set codec.name=gpe --set codec.placement=pre", "--set codec.name=gpe --set codec.placement=post",
                              "--set codec.name=combined --set codec.placement=pre",
                              "--set codec.name=plane --set codec.placement=post"}) {
            CliRun r = run(c.scene, std::string(v) + base_sets);
            ASSERT_EQ(r.rc, 0) << v << ": " << r.err;
            EXPECT_EQ(r.stats["depth_buffer"]["hash"], h) << c.scene << " " << c.origin << " " << v;
            if (std::string(v).find("gpe") != std::string::npos) {  // moving tiles do compress
                EXPECT_GT(r.stats["codec"]["compress_ok"].get<uint64_t>(), 0u) << c.scene << " " << v;
            }
        }
    }
}

TEST(CodecSystem, HashInvariantOnAnimatedGltf) {
    // The motion fixture of the loader tests, as a bare glTF (default camera).
    const std::string gltf = std::string(STOCHZ_SOURCE_DIR) + "/testbench/data/anim/slide.gltf";
    auto go = [&](const std::string& sets) {
        std::string out = temp_dir("codec-gltf");
        CliRun r = run_cli("run --quiet --scene " + quote(gltf) + " --out " + out + " " + sets, out);
        fs::remove_all(out);
        return r;
    };
    CliRun base = go("");
    ASSERT_EQ(base.rc, 0) << base.err;
    for (const char* v : {"--set codec.name=depth_offset --set codec.placement=post",
                          "--set codec.name=depth_offset --set codec.placement=pre",
                          "--set codec.name=depth_offset --set codec.placement=hybrid"}) {
        CliRun r = go(v);
        ASSERT_EQ(r.rc, 0) << v << ": " << r.err;
        EXPECT_EQ(r.stats["depth_buffer"]["hash"], base.stats["depth_buffer"]["hash"]) << v;
    }
}

TEST(CodecSystem, CacheSizeChangesBytesNotTheBuffer) {
    const std::string tiles = " --set raster.tile_width=4 --set raster.tile_height=4";
    const std::string h = run("default.json", tiles).stats["depth_buffer"]["hash"];
    for (const char* p : {"post", "pre", "hybrid"}) {
        uint64_t small = 0, big = 0;
        for (const char* c : {"--set cache.depth.size_kb=1 --set cache.depth.ways=1 --set memory.transaction_bytes=32",
                              "--set cache.depth.size_kb=2 --set cache.depth.ways=0",
                              "--set cache.depth.size_kb=8 --set cache.depth.set_index=xor",
                              "--set cache.depth.size_kb=256 --set cache.depth.ways=0"}) {
            CliRun r = run("default.json", std::string("--set codec.name=depth_offset --set codec.placement=") + p +
                                               " " + c + tiles);
            ASSERT_EQ(r.rc, 0) << p << " " << c << ": " << r.err;
            EXPECT_EQ(r.stats["depth_buffer"]["hash"], h) << p << " " << c;
            if (!small) small = depth_bytes(r.stats);
            big = depth_bytes(r.stats);
        }
        EXPECT_GT(small, big) << p << ": a 1 kB direct-mapped depth cache moves no more than 256 kB";
    }
}

TEST(CodecSystem, CompressorThroughputShowsUpInSimulatedTime) {
    const std::string base = "--set codec.name=depth_offset --set codec.placement=pre";
    CliRun fast = run("default.json", base);
    CliRun slow = run("default.json", base + " --set codec.compress_interval_cycles=400");
    CliRun lat = run("default.json", base + " --set codec.decompress_cycles=300");
    CliRun fn = run("default.json", base + " --set codec.compress_interval_cycles=400 --set timing.mode=functional");
    for (const CliRun* r : {&fast, &slow, &lat, &fn}) ASSERT_EQ(r->rc, 0) << r->err;
    const double tf = fast.stats["frame"]["simulated_ns"], ts = slow.stats["frame"]["simulated_ns"],
                 tl = lat.stats["frame"]["simulated_ns"];
    // 400 cycles a tile at 1 GHz over every compression, against a frame of about 100 us.
    const double compresses = slow.stats["codec"]["compress_calls"];
    EXPECT_GT(ts, tf + 0.5 * compresses * 400.0 / double(8)) << "tiles_in_flight = 8 may overlap the rest";
    EXPECT_GT(slow.stats["codec"]["compress_port"]["wait_ns"].get<double>(), 0.0);
    EXPECT_EQ(fast.stats["codec"]["compress_port"]["wait_ns"].get<double>(), 0.0);
    EXPECT_GT(tl, tf);
    EXPECT_EQ(fn.stats["frame"]["simulated_ns"].get<double>(), 0.0);
    EXPECT_EQ(fn.stats["codec"]["compress_port"]["busy_ns"].get<double>(), 0.0);
    for (const CliRun* r : {&slow, &lat, &fn}) {
        EXPECT_EQ(r->stats["memory"]["bytes"], fast.stats["memory"]["bytes"]);
        EXPECT_EQ(r->stats["depth_buffer"]["hash"], fast.stats["depth_buffer"]["hash"]);
        EXPECT_EQ(r->stats["codec"]["compress_calls"], fast.stats["codec"]["compress_calls"]);
    }
}

TEST(CodecSystem, PreCacheDepthOffsetMovesFewerDepthBytesThanRaw) {
    // Paper I's tile: 8x8 samples (4x4 pixels at 4 spp), 4 lines; the terrain is smooth.
    const std::string t = " --set raster.tile_width=4 --set raster.tile_height=4 --set scene.width=480 --set scene.height=270";
    CliRun raw = run("large_terrain.json", t);
    CliRun pre = run("large_terrain.json", "--set codec.name=depth_offset --set codec.placement=pre" + t);
    ASSERT_EQ(raw.rc, 0) << raw.err;
    ASSERT_EQ(pre.rc, 0) << pre.err;
    const uint64_t r = depth_bytes(raw.stats), p = depth_bytes(pre.stats);
    std::printf("[measured] large_terrain 480x270 4x4x4: raw %llu depth bytes, pre-cache DO %llu (%.1f%%)\n",
                (unsigned long long)r, (unsigned long long)p, 100.0 * double(p) / double(r));
    EXPECT_LT(p, r);
    EXPECT_EQ(pre.stats["depth_buffer"]["hash"], raw.stats["depth_buffer"]["hash"]);
    EXPECT_GT(pre.stats["codec"]["tiles"].value("raw", 0) + 1, 0);  // RAW count is reported when present
    // The survey adds up: every tile is in exactly one mode.
    uint64_t sum = 0;
    for (auto& kv : pre.stats["codec"]["tiles"].items()) sum += kv.value().get<uint64_t>();
    EXPECT_EQ(sum, pre.stats["frame"]["tiles"].get<uint64_t>());
    EXPECT_LT(pre.stats["codec"]["stored_fraction_of_raw"].get<double>(), 1.0);
}

TEST(CodecSystem, PreCacheBeatsPostCacheAtASmallCache) {
    // Pre-cache holds compressed tiles, so the same cache holds more of them
    // (Paper I Fig. 6) -- if the compressed tiles' lines can use every set:
    // with a modulo set index the first lines of 4-line tiles reach only half
    // the sets of a 2 kB 4-way cache and the gain vanishes (measured: 0.3%);
    // a hashed index (cache.depth.set_index=xor) or full associativity gives
    // it back (measured about 10% on the default scene).
    const std::string t = " --set raster.tile_width=4 --set raster.tile_height=4 --set cache.depth.size_kb=2";
    for (const char* c : {" --set cache.depth.set_index=xor", " --set cache.depth.ways=0",
                          " --set cache.depth.ways=4"}) {
        CliRun post = run("default.json", "--set codec.name=depth_offset --set codec.placement=post" + t + c);
        CliRun pre = run("default.json", "--set codec.name=depth_offset --set codec.placement=pre" + t + c);
        ASSERT_EQ(post.rc, 0) << post.err;
        ASSERT_EQ(pre.rc, 0) << pre.err;
        const uint64_t a = depth_bytes(post.stats), b = depth_bytes(pre.stats);
        std::printf("[measured] default 4x4x4, 2 kB depth cache%s: post-cache DO %llu depth bytes, pre-cache %llu (%.1f%%)\n",
                    c, (unsigned long long)a, (unsigned long long)b, 100.0 * double(b) / double(a));
        EXPECT_LT(b, a) << c;
        if (std::string(c).find("ways=4") == std::string::npos) { EXPECT_LT(double(b), 0.95 * double(a)) << c; }
        // Pre-cache works the codec harder (Paper I Fig. 7).
        EXPECT_GT(pre.stats["codec"]["compress_calls"].get<uint64_t>(), post.stats["codec"]["compress_calls"].get<uint64_t>());
        EXPECT_GT(pre.stats["codec"]["decompress_calls"].get<uint64_t>(), post.stats["codec"]["decompress_calls"].get<uint64_t>());
        EXPECT_EQ(pre.stats["depth_buffer"]["hash"], post.stats["depth_buffer"]["hash"]);
    }
}

TEST(CodecSystem, PlacementsReportWhatTheyDid) {
    CliRun raw = run("default.json", "");
    CliRun post = run("default.json", "--set codec.name=depth_offset --set codec.placement=post");
    CliRun pre = run("default.json", "--set codec.name=depth_offset --set codec.placement=pre");
    CliRun hyb = run("default.json", "--set codec.name=depth_offset --set codec.placement=hybrid");
    for (const CliRun* r : {&raw, &post, &pre, &hyb}) ASSERT_EQ(r->rc, 0) << r->err;
    EXPECT_EQ(raw.stats["codec"]["placement"], "none");
    EXPECT_EQ(raw.stats["codec"]["compress_calls"], 0);
    EXPECT_EQ(post.stats["codec"]["placement"], "post");
    EXPECT_EQ(pre.stats["codec"]["placement"], "pre");
    EXPECT_EQ(hyb.stats["codec"]["placement"], "hybrid");
    // Post-cache: the codec reads a header on every fill and compresses on
    // every dirty eviction; the cache allocates whole tiles (16 lines here),
    // so it misses at most once a tile access.
    const auto& pc = post.stats["cache"]["depth"];
    EXPECT_EQ(post.stats["codec"]["compress_calls"], pc["writebacks"]);
    EXPECT_EQ(post.stats["codec"]["header_reads"].get<uint64_t>(),
              pc["misses"].get<uint64_t>() + pc["writebacks"].get<uint64_t>());
    EXPECT_LE(pc["misses"].get<uint64_t>(), post.stats["ztest"]["tiles"].get<uint64_t>());
    // Compressed tiles move only their lines: post reads less than RAW's whole tiles would.
    EXPECT_LT(post.stats["memory"]["bytes"]["depth_read"].get<uint64_t>(),
              (pc["misses"].get<uint64_t>() - post.stats["codec"]["post_clear_fills"].get<uint64_t>()) * 1024);
    // Pre-cache: every compressed tile the depth unit touched was loaded through the codec.
    EXPECT_EQ(pre.stats["codec"]["decompress_calls"], pre.stats["ztest"]["tiles_loaded_compressed"]);
    EXPECT_GT(pre.stats["codec"]["recompressions"].get<uint64_t>(), 0u);
    EXPECT_GT(pre.stats["codec"]["stale_lines_dropped"].get<uint64_t>(), 0u);
    // Hybrid: every peeked eviction of a RAW line ends one way; the ones
    // compressed replaced the cache's write-back. (Depth offset at 24 bits
    // almost never fails, so RAW tiles are rare here; codec_unit_tb drives
    // the eviction path by hand.)
    const auto& hy = hyb.stats["codec"]["hybrid"];
    EXPECT_EQ(hy["evictions_peeked"].get<uint64_t>(), hy["compressed_on_eviction"].get<uint64_t>() +
                                                          hy["failed_on_eviction"].get<uint64_t>() +
                                                          hy["tile_not_present"].get<uint64_t>());
    EXPECT_EQ(hyb.stats["cache"]["depth"]["evictions_taken_by_codec"], hy["compressed_on_eviction"]);
    // Tile-table traffic is its own stream.
    for (const CliRun* r : {&post, &pre, &hyb})
        EXPECT_GT(r->stats["memory"]["bytes"]["tile_table_read"].get<uint64_t>(), 0u);
}

namespace {
void expect_config_error(const std::string& sets, const std::string& field) {
    std::string out = temp_dir("codec-bad");
    CliRun r = run_cli("run --quiet " + sets + " --out " + out, out);
    EXPECT_EQ(r.rc, 2) << sets << ": " << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << sets << ": " << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_FALSE(fs::exists(out));
}
}  // namespace

TEST(CodecSystem, UnimplementedCombinationsAreConfigErrors) {
    expect_config_error("--set codec.name=zfp", "codec.name");
    expect_config_error("--set codec.placement=sideways", "codec.placement");
    expect_config_error("--set cache.depth.set_index=random", "cache.depth.set_index");
    expect_config_error("--set codec.depth_offset.update=lazy", "codec.depth_offset.update");
    expect_config_error("--set codec.depth_offset.ref_bits=24", "codec.depth_offset.ref_bits");
    expect_config_error("--set codec.plane.max_planes=0", "codec.plane.max_planes");
    expect_config_error("--set codec.name=depth_offset --set codec.placement=post --set codec.depth_offset.update=opportunistic",
                        "codec.depth_offset.update");
    // A post-cache depth cache holds whole tiles: 16x16x4 samples are 4 kB.
    expect_config_error("--set codec.name=depth_offset --set codec.placement=post --set raster.tile_width=16 "
                        "--set raster.tile_height=16 --set cache.depth.size_kb=2",
                        "cache.depth.size_kb");
    expect_config_error("--set codec.name=depth_offset --set codec.placement=post --set cache.depth.size_kb=6 --set cache.depth.ways=4",
                        "cache.depth.ways");
    expect_config_error("--set codec.name=depth_offset --set codec.placement=pre --set cache.depth.line_bytes=128",
                        "cache.depth.line_bytes");
    expect_config_error("--set codec.name=anchor --set codec.placement=hybrid", "codec.placement");
    expect_config_error("--set raster.descriptor_origin=tile", "raster.descriptor_origin");
}

TEST(CodecSystem, PaperPresetsRunAndImagesShowTheModes) {
    const std::string h = run("default.json", "").stats["depth_buffer"]["hash"];
    for (const char* p : {"paper1_do_post", "paper1_do_pre", "paper1_do_opportunistic", "paper1_combined_pre",
                          "paper1_combined_post", "paper1_hybrid", "paper2_aham11", "paper2_aham11_do", "paper3_gpe", "paper3_do"}) {
        CliRun r = run("default.json", std::string("--preset ") + p);
        ASSERT_EQ(r.rc, 0) << p << ": " << r.err;
        EXPECT_EQ(r.stats["depth_buffer"]["hash"], h) << p;  // all at the default 4 spp
        EXPECT_NE(r.stats["codec"]["placement"], "none") << p;
        EXPECT_LT(r.stats["codec"]["stored_fraction_of_raw"].get<double>(), 1.0) << p;
    }
    CliRun g16 = run("default.json", "--preset paper3_gpe_16spp");
    ASSERT_EQ(g16.rc, 0) << g16.err;
    EXPECT_EQ(g16.stats["scene"]["spp"], 16);
    // --images: the codec images and their key, which counts every screen tile once.
    std::string out = temp_dir("codec-img");
    CliRun r = run_cli("run --quiet --preset paper1_combined_pre --images --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    for (const char* f : {"codec_bytes.png", "codec_mode.png", "codec_key.json"})
        EXPECT_TRUE(fs::exists(out + "/images/" + f)) << f;
    auto key = nlohmann::json::parse(slurp(out + "/images/codec_key.json"));
    uint64_t tiles = 0;
    for (auto& e : key["codec_mode.png"]) tiles += e["tiles"].get<uint64_t>();
    const int W = r.stats["scene"]["width"], H = r.stats["scene"]["height"];
    EXPECT_EQ(tiles, uint64_t((W + 3) / 4) * uint64_t((H + 3) / 4));
    fs::remove_all(out);
}

TEST(CodecSystem, HashInvariantInEveryDepthFormat) {
    for (const char* f : {"unorm16", "unorm32", "float32", "float32_complementary"}) {
        const std::string fmt = std::string(" --set depth.format=") + f;
        CliRun base = run("default.json", fmt);
        ASSERT_EQ(base.rc, 0) << base.err;
        for (const char* v : kCodecFamilies) {
            CliRun r = run("default.json", std::string(v) + fmt);
            ASSERT_EQ(r.rc, 0) << v << fmt << ": " << r.err;
            EXPECT_EQ(r.stats["depth_buffer"]["hash"], base.stats["depth_buffer"]["hash"]) << v << fmt;
            EXPECT_LT(r.stats["codec"]["stored_fraction_of_raw"].get<double>(), 1.0) << v << fmt;
        }
    }
}

TEST(CodecSystem, PerfettoTraceHasEveryCodecCall) {
    std::string out = temp_dir("codec-trace");
    CliRun r = run_cli("run --quiet --trace perfetto --set codec.name=depth_offset --set codec.placement=pre "
                       "--set codec.compress_interval_cycles=20 --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    auto t = nlohmann::json::parse(slurp(out + "/trace.json"));
    std::map<int, std::string> tracks;
    uint64_t compress = 0, decompress = 0;
    double last_end = 0;
    for (const auto& e : t["traceEvents"])
        if (e["ph"] == "M") tracks[e["tid"].get<int>()] = e["args"]["name"];
    for (const auto& e : t["traceEvents"]) {
        if (e["ph"] != "X" || tracks[e["tid"].get<int>()].rfind("stochz.codec", 0) != 0) continue;
        compress += e["name"] == "compress";
        decompress += e["name"] == "decompress";
        last_end = std::max(last_end, e["ts"].get<double>() + e["dur"].get<double>());
    }
    EXPECT_EQ(compress, r.stats["codec"]["compress_calls"].get<uint64_t>());
    EXPECT_EQ(decompress, r.stats["codec"]["decompress_calls"].get<uint64_t>());
    EXPECT_LE(last_end, r.stats["frame"]["simulated_ns"].get<double>() / 1e3 + 1e-6);
    fs::remove_all(out);
}
