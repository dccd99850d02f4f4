// Capture and replay (docs/CAPTURE.md, docs/VERIFICATION.md): every block
// replayed alone from captures of the default scene, chess_motion,
// chess_defocus, render_flow, a pre-cache codec preset and feedback HiZ
// reproduces every recorded output bit for bit; planted faults are reported
// at the first transaction they change; bad captures are one-line errors
// with exit 2; a capture changes nothing in the run it records.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <unistd.h>

#include "testbench/system/cli_util.h"
#include "tlm/capture_format.h"
#include "tlm/capture_links.h"
#include "tlm/replay.h"

namespace {

using namespace stochz_test;
namespace fs = std::filesystem;

const char* kSmall = " --set scene.width=96 --set scene.height=64";

struct CaptureCase {
    const char* name;
    std::string args;  // run arguments (scene, preset, sets)
};

const std::vector<CaptureCase>& cases() {
    static const std::vector<CaptureCase> c = {
        {"default", std::string(kSmall)},
        {"chess_motion", "--scene " + scene_path("chess_motion.json") + kSmall},
        {"chess_defocus", "--scene " + scene_path("chess_defocus.json") + kSmall},
        {"render_flow", "--scene " + scene_path("render_flow.json") + kSmall},
        {"paper1_do_pre", "--preset paper1_do_pre" + std::string(kSmall)},
        {"feedback", "--set hiz.algorithm=feedback" + std::string(kSmall)},
    };
    return c;
}

// One capture per case, shared by the test processes of this build (made
// once, moved into place atomically; keyed by the binary's time stamp).
std::string capture_of(const CaptureCase& c) {
    const auto stamp = fs::last_write_time(STOCHZ_BINARY).time_since_epoch().count();
    const fs::path dir = fs::temp_directory_path() / ("stochz-capture-" + std::to_string(stamp) + "-" + c.name);
    if (fs::exists(dir / "capture" / "frontend-rasterizer.stzcap")) return (dir / "capture").string();
    const std::string tmp = temp_dir(std::string("cap-") + c.name);
    CliRun r = run_cli("run --quiet --capture all " + c.args + " --out " + tmp, tmp);
    EXPECT_EQ(r.rc, 0) << r.err;
    std::error_code ec;
    fs::rename(tmp, dir, ec);  // another process may have won: use its capture
    if (ec) fs::remove_all(tmp);
    return (dir / "capture").string();
}

void replay_every_case(const std::string& block) {
    for (const auto& c : cases()) {
        const std::string cap = capture_of(c);
        const std::string out = temp_dir("replay-" + block);
        CliRun r = run_cli("replay --capture " + cap + " --block " + block + " --out " + out);
        EXPECT_EQ(r.rc, 0) << c.name << ": " << r.err;
        EXPECT_NE(r.out.find("all match"), std::string::npos) << c.name << ": " << r.out;
        nlohmann::json j = nlohmann::json::parse(slurp(out + "/replay.json"));
        EXPECT_TRUE(j["match"].get<bool>()) << c.name;
        // Not vacuous: the block saw its traffic and was compared on it.
        EXPECT_GT(j["compared"].get<uint64_t>(), 10u) << c.name << " " << block;
        uint64_t total = 0;
        for (auto& [k, v] : j["transactions_per_link"].items()) total += v.get<uint64_t>();
        EXPECT_GT(total, 10u) << c.name << " " << block;
        fs::remove_all(out);
    }
}

TEST(Replay, FrontEndReproducesEveryOutput) { replay_every_case("frontend"); }
TEST(Replay, RasterizerReproducesEveryOutput) { replay_every_case("rasterizer"); }
TEST(Replay, HizReproducesEveryOutput) { replay_every_case("hiz"); }
TEST(Replay, FragmentShaderReproducesEveryOutput) { replay_every_case("fragment_shader"); }
TEST(Replay, DepthUnitReproducesEveryOutput) { replay_every_case("depth_unit"); }
TEST(Replay, CodecReproducesEveryOutput) { replay_every_case("codec"); }
TEST(Replay, DepthCacheReproducesEveryOutput) { replay_every_case("depth_cache"); }
TEST(Replay, HizCacheReproducesEveryOutput) { replay_every_case("hiz_cache"); }
TEST(Replay, TileTableCacheReproducesEveryOutput) { replay_every_case("tile_table_cache"); }
TEST(Replay, BusReproducesEveryOutput) { replay_every_case("bus"); }
TEST(Replay, MemoryReproducesEveryOutput) { replay_every_case("memory"); }

// The capture writer is a bystander: same figures and buffer with and without it.
TEST(Capture, ChangesNothingInTheRunItRecords) {
    for (const char* extra : {"", " --preset paper1_do_pre", " --set hiz.algorithm=feedback --set hiz.feedback_trigger=eviction",
                              " --set memory.model=ddr4_2400"}) {
        const std::string a = temp_dir("cap-off"), b = temp_dir("cap-on");
        CliRun off = run_cli(std::string("run --quiet") + kSmall + extra + " --out " + a, a);
        CliRun on = run_cli(std::string("run --quiet --capture all") + kSmall + extra + " --out " + b, b);
        ASSERT_EQ(off.rc, 0) << off.err;
        ASSERT_EQ(on.rc, 0) << on.err;
        nlohmann::json x = off.stats, y = on.stats;
        for (auto* j : {&x, &y}) {
            (*j)["frame"].erase("wall_s");
            (*j)["frame"].erase("peak_rss_kb");
            j->erase("capture");
        }
        EXPECT_EQ(x, y) << extra;
        EXPECT_GT(on.stats["capture"]["records"].get<uint64_t>(), 1000u);
        EXPECT_TRUE(fs::exists(b + "/capture/bus-memory.stzcap"));
        EXPECT_FALSE(fs::exists(a + "/capture"));
        fs::remove_all(a);
        fs::remove_all(b);
    }
}

TEST(Capture, BadLinkNamesAndUnsupportedModesAreBadInput) {
    const std::string out = temp_dir("cap-bad");
    CliRun r = run_cli(std::string("run --quiet --capture hiz-nowhere") + kSmall + " --out " + out);
    EXPECT_EQ(r.rc, 2);
    EXPECT_NE(r.err.find("hiz-nowhere"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("rasterizer-hiz"), std::string::npos) << r.err;  // lists the links there are
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    r = run_cli(std::string("run --quiet --capture all --set timing.mode=at") + kSmall + " --out " + out);
    EXPECT_EQ(r.rc, 2);
    EXPECT_NE(r.err.find("timing.mode"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    // Nothing half-written beside --out either.
    for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
        EXPECT_EQ(e.path().string().find(fs::path(out).filename().string() + ".capture-partial"), std::string::npos);
}

// Only the links asked for are written.
TEST(Capture, OnlyTheNamedLinks) {
    const std::string out = temp_dir("cap-some");
    CliRun r = run_cli(std::string("run --quiet --capture rasterizer-hiz,bus-memory") + kSmall + " --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(out + "/capture")) files.push_back(e.path().filename().string());
    std::sort(files.begin(), files.end());
    EXPECT_EQ(files, (std::vector<std::string>{"bus-memory.stzcap", "rasterizer-hiz.stzcap"}));
    // The memory block replays from its one file.
    CliRun p = run_cli("replay --capture " + out + "/capture/bus-memory.stzcap --block memory");
    EXPECT_EQ(p.rc, 0) << p.err;
    // A block whose links are missing is bad input naming the link.
    p = run_cli("replay --capture " + out + "/capture --block hiz");
    EXPECT_EQ(p.rc, 2);
    EXPECT_NE(p.err.find("depth_unit-hiz"), std::string::npos) << p.err;
    fs::remove_all(out);
}

// A fault inside a block (one more HiZ latency cycle than the capture was
// made with) is reported at the first transaction it changes: the first tile
// HiZ forwards, one cycle late. The expected time is the recorded one.
TEST(Replay, ChangedBlockTimingIsReportedAtTheFirstTransactionItChanges) {
    const std::string cap = capture_of(cases()[0]);
    CliRun r = run_cli("replay --capture " + cap + " --block hiz --set hiz.latency_cycles=5");
    ASSERT_EQ(r.rc, 1) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const auto f = stochz::capfmt::read_file(cap + "/hiz-fragment_shader.stzcap");
    ASSERT_FALSE(f.records.empty());
    const auto& r0 = f.records[0];
    char exp[64], act[64];
    std::snprintf(exp, sizeof exp, "expected %.3f ns", double(r0.now + r0.delay_in) / 1000.0);
    std::snprintf(act, sizeof act, "actual %.3f ns", double(r0.now + r0.delay_in + 1000) / 1000.0);  // 1 cycle at 1 GHz
    EXPECT_NE(r.err.find("on link hiz-fragment_shader, transaction #0 "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("field arrival"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(exp), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(act), std::string::npos) << r.err;
}

// Truncated, corrupt, mixed and missing captures: exit 2, one line naming the file.
TEST(Replay, BadCapturesAreOneLineErrors) {
    const std::string cap = capture_of(cases()[0]);
    const std::string dir = temp_dir("cap-bad");
    fs::create_directories(dir);
    fs::copy(cap, dir, fs::copy_options::recursive);
    const std::string file = dir + "/hiz-hiz_cache.stzcap";
    const auto size = fs::file_size(file);
    auto one_line = [](const CliRun& r) { return std::count(r.err.begin(), r.err.end(), '\n') == 1; };

    fs::resize_file(file, size - 37);
    CliRun r = run_cli("replay --capture " + dir + " --block hiz");
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_TRUE(one_line(r)) << r.err;
    EXPECT_NE(r.err.find("hiz-hiz_cache.stzcap"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;

    fs::copy_file(cap + "/hiz-hiz_cache.stzcap", file, fs::copy_options::overwrite_existing);
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(std::streamoff(size / 2));
        char c;
        f.get(c);
        f.seekp(std::streamoff(size / 2));
        f.put(char(c ^ 0x10));
    }
    r = run_cli("replay --capture " + dir + " --block hiz");
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_TRUE(one_line(r)) << r.err;
    EXPECT_NE(r.err.find("corrupt"), std::string::npos) << r.err;

    std::ofstream(file, std::ios::binary | std::ios::trunc) << "STZCAP";
    r = run_cli("replay --capture " + dir + " --block hiz");
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_TRUE(one_line(r)) << r.err;

    // A file of another run in the folder.
    const std::string other = capture_of(cases()[1]);
    fs::copy_file(other + "/hiz-hiz_cache.stzcap", file, fs::copy_options::overwrite_existing);
    r = run_cli("replay --capture " + dir + " --block hiz");
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_NE(r.err.find("another run"), std::string::npos) << r.err;

    r = run_cli("replay --capture " + dir + "/nothing --block hiz");
    EXPECT_EQ(r.rc, 2) << r.err;
    r = run_cli("replay --capture " + cap + " --block gpu");
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_NE(r.err.find("gpu"), std::string::npos) << r.err;
    fs::remove_all(dir);
}

// A fault planted at a block's output port (the test hook of replay_block):
// the report names that very transaction and field.
TEST(Replay, PlantedOutputFaultIsReportedAtThatTransaction) {
    const std::string cap = capture_of(cases()[0]);
    const auto f = stochz::capfmt::read_file(cap + "/depth_unit-depth_cache.stzcap");
    // The 10th write of a line by the depth unit, found by reading the file.
    uint64_t target = UINT64_MAX, writes = 0;
    for (const auto& rec : f.records) {
        stochz::cap::LineReq q;
        stochz::cap::decode(rec.req, [&](auto& v) { stochz::cap::req_fields(v, q); });
        if (q.command == tlm::TLM_WRITE_COMMAND && ++writes == 10) { target = rec.index; break; }
    }
    ASSERT_NE(target, UINT64_MAX);
    stochz::ReplayOptions o;
    o.capture = cap;
    o.block = "depth_unit";
    stochz::ReplayResult r = stochz::replay_block(o, [&](const std::string& link, uint64_t index, stochz::capfmt::Bytes& req) {
        if (link == "depth_unit-depth_cache" && index == target) req[req.size() - 3] ^= 0x01;  // a bit of sample word 15
    });
    ASSERT_TRUE(r.first.found);
    EXPECT_EQ(r.first.link, "depth_unit-depth_cache");
    EXPECT_EQ(r.first.index, target);
    EXPECT_EQ(r.first.field, "data[15]");
    EXPECT_EQ(r.first.where, "request");
}

}  // namespace

namespace {

using namespace stochz_test;
namespace fs = std::filesystem;

struct Decision {
    uint32_t tile, triangle, decision;
    bool operator==(const Decision& o) const { return tile == o.tile && triangle == o.triangle && decision == o.decision; }
};

// Every tile HiZ did not cull, with its decision, from a capture (the culled
// ones are the rasterizer's tiles that are missing here).
std::vector<Decision> forwarded(const std::string& file) {
    std::vector<Decision> v;
    const auto f = stochz::capfmt::read_file(file);
    const int spt = f.header["samples_per_tile"].get<int>();
    for (const auto& r : f.records) {
        stochz::TileTxn t{};
        stochz::cap::TileStore st;
        stochz::cap::decode(r.req, [&](auto& x) { stochz::cap::req_fields(x, t, &st, spt); });
        v.push_back({t.tile_index, t.triangle_id, uint32_t(t.decision)});
    }
    return v;
}

// With the RTL core selected the frame is the C++ core's: depth buffer and
// every HiZ decision, on every scene in scenes/ (only the HiZ latency differs).
TEST(ZmaskRtl, SameDepthBufferAndDecisionsAsTheCppCoreOnEveryScene) {
    int scenes = 0;
    for (const auto& e : fs::directory_iterator(std::string(STOCHZ_SOURCE_DIR) + "/scenes")) {
        if (e.path().extension() != ".json") continue;
        ++scenes;
        const std::string base = std::string("run --quiet --scene ") + e.path().string() +
                                 " --set scene.width=80 --set scene.height=48 --set hiz.algorithm=zmask"
                                 " --capture rasterizer-hiz,hiz-fragment_shader";
        const std::string a = temp_dir("zcpp"), b = temp_dir("zrtl");
        CliRun c = run_cli(base + " --out " + a, a), r = run_cli(base + " --set hiz.core=rtl --out " + b, b);
        ASSERT_EQ(c.rc, 0) << e.path() << c.err;
        ASSERT_EQ(r.rc, 0) << e.path() << r.err;
        EXPECT_EQ(c.stats["depth_buffer"]["hash"], r.stats["depth_buffer"]["hash"]) << e.path();
        EXPECT_EQ(c.stats["hiz"]["tiles_tested"], r.stats["hiz"]["tiles_tested"]) << e.path();
        EXPECT_EQ(c.stats["hiz"]["coarse_updates"], r.stats["hiz"]["coarse_updates"]) << e.path();
        const auto dc = forwarded(a + "/capture/hiz-fragment_shader.stzcap");
        const auto dr = forwarded(b + "/capture/hiz-fragment_shader.stzcap");
        EXPECT_GT(dc.size(), 0u) << e.path();
        EXPECT_TRUE(dc == dr) << e.path() << ": " << dc.size() << " vs " << dr.size() << " tiles forwarded";
        fs::remove_all(a);
        fs::remove_all(b);
    }
    EXPECT_GE(scenes, 10);
}

// The hardware team's flow: a capture from the model (C++ core) replayed
// into the RTL HiZ; data match exactly, times by the RTL's own latency.
TEST(ZmaskRtl, ReplayDrivesTheRtlBlockFromACapture) {
    const std::string a = temp_dir("zcap"), b = temp_dir("zcap-rtl");
    const std::string run = std::string("run --quiet --capture all --set hiz.algorithm=zmask") + kSmall;
    ASSERT_EQ(run_cli(run + " --out " + a, a).rc, 0);
    ASSERT_EQ(run_cli(run + " --set hiz.core=rtl --out " + b, b).rc, 0);
    CliRun r = run_cli("replay --capture " + a + "/capture --block hiz --set hiz.core=rtl --ignore-times");
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("all match (times ignored)"), std::string::npos) << r.out;
    // Without --ignore-times the RTL's latency shows at the first forwarded tile.
    r = run_cli("replay --capture " + a + "/capture --block hiz --set hiz.core=rtl");
    EXPECT_EQ(r.rc, 1) << r.err;
    EXPECT_NE(r.err.find("hiz-fragment_shader, transaction #0"), std::string::npos) << r.err;
    // A capture made with the RTL replays into the RTL with its times too.
    r = run_cli("replay --capture " + b + "/capture --block hiz");
    EXPECT_EQ(r.rc, 0) << r.err;
    fs::remove_all(a);
    fs::remove_all(b);
}

}  // namespace
