// `stochz run --record` and `stochz view` (docs/RECORD.md, docs/VIEWER.md):
// the event log against the run's own figures. Summed events must give
// stats.json's counters (cache hits, misses, evictions, write-backs; bytes,
// transactions, latency histograms and the bandwidth series per stream; HiZ
// decisions; samples; feedback; codec calls), the written samples replayed
// from the clear value must give depth.bin word for word, and recording must
// change no figure. The browser side is viewer/test/test_viewer_browser.py.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>

#include <cmath>
#include <map>

#include "tlm/record.h"
#include "testbench/system/cli_util.h"

using namespace stochz_test;
namespace fs = std::filesystem;
using nlohmann::json;
using stochz::RecordLog;

namespace {

struct Recorded {
    std::string out;
    CliRun run;
    RecordLog log;
};

Recorded record(const std::string& args, const std::string& tag = "rec") {
    Recorded r;
    r.out = temp_dir(tag);
    r.run = run_cli("run --record --quiet --out " + r.out + " " + args, r.out);
    if (r.run.rc == 0) r.log = RecordLog::read(r.out + "/record.bin");
    return r;
}

uint64_t count_if(const RecordLog& L, const std::string& table, const std::function<bool(uint64_t)>& f) {
    uint64_t n = 0;
    for (uint64_t i = 0, e = L.rows(table); i < e; ++i) n += f(i);
    return n;
}

const json& at(const json& s, const std::string& dotted) {
    const json* j = &s;
    size_t a = 0;
    while (true) {
        const size_t d = dotted.find('.', a);
        j = &j->at(dotted.substr(a, d == std::string::npos ? std::string::npos : d - a));
        if (d == std::string::npos) return *j;
        a = d + 1;
    }
}

struct Config { const char* name; const char* args; };
void PrintTo(const Config& c, std::ostream* os) { *os << c.name; }
const Config kConfigs[] = {
    {"default", ""},
    {"feedback", "--set hiz.algorithm=feedback"},
    {"instant_feedback_on_eviction",
     "--set hiz.algorithm=instant_feedback --set hiz.feedback_trigger=eviction --set cache.depth.size_kb=4"},
    {"do_pre", "--preset paper1_do_pre"},
    {"combined_post", "--preset paper1_combined_post"},
    {"hybrid", "--preset paper1_hybrid"},
    {"zmask", "--set hiz.algorithm=zmask"},
    {"packed_zmask", "--set hiz.algorithm=packed_zmask"},
    {"tzslice", "--set hiz.algorithm=tzslice"},
    {"long_lines", "--set cache.depth.line_bytes=256 --set cache.hiz.line_bytes=128 --set memory.transaction_bytes=32"},
    {"chess_motion", "--scene SCENE:chess_motion.json --set scene.width=320 --set scene.height=180"},
    {"sample_groups", "--set raster.tile_samples=2"},
    {"render_states", "--scene SCENE:render_states.json"},
    {"zmask_rtl", "--set hiz.algorithm=zmask --set hiz.core=rtl"},  // the Verilated ZMASK core
    {"brute_traversal", "--scene SCENE:chess_defocus.json --set scene.width=320 --set scene.height=180 --set raster.traversal=brute"},
};

std::string expand(std::string a) {
    const std::string k = "SCENE:";
    for (size_t p; (p = a.find(k)) != std::string::npos;) {
        const size_t e = a.find(' ', p);
        const std::string name = a.substr(p + k.size(), e == std::string::npos ? std::string::npos : e - p - k.size());
        a.replace(p, k.size() + name.size(), quote(scene_path(name)));
    }
    return a;
}

class RecordAgrees : public ::testing::TestWithParam<Config> {};

TEST_P(RecordAgrees, WithStatsAndDepthBuffer) {
    Recorded R = record(expand(GetParam().args));
    ASSERT_EQ(R.run.rc, 0) << R.run.err;
    const RecordLog& L = R.log;
    const json& s = R.run.stats;
    const json& f = L.frame();

    // Caches: every hit, fill (or allocation without fetch), eviction and write-back.
    const uint8_t* cc = L.col<uint8_t>("cache", "cache");
    const uint8_t* kind = L.col<uint8_t>("cache", "kind");
    const uint64_t* ct = L.col<uint64_t>("cache", "time");
    const uint64_t* cd = L.col<uint64_t>("cache", "done");
    using K = stochz::rec::CacheKind;
    const char* names[3] = {"depth", "hiz", "tile_table"};
    for (int c = 0; c < 3; ++c) {
        auto n = [&](K k) { return count_if(L, "cache", [&](uint64_t i) { return cc[i] == c && (kind[i] & 0x3f) == uint8_t(k); }); };
        const std::string p = std::string("cache.") + names[c];
        EXPECT_EQ(n(K::Hit), at(s, p + ".hits").get<uint64_t>()) << p;
        EXPECT_EQ(n(K::Fill) + n(K::Alloc), at(s, p + ".misses").get<uint64_t>()) << p;
        EXPECT_EQ(n(K::Evict), at(s, p + ".evictions").get<uint64_t>()) << p;
        EXPECT_EQ(n(K::WriteBack), at(s, p + ".writebacks").get<uint64_t>()) << p;
        const json& cj = at(s, p);
        EXPECT_EQ(n(K::WriteBackByCodec), cj.value("evictions_taken_by_codec", uint64_t(0))) << p;
        EXPECT_EQ(n(K::Drop), cj.value("lines_dropped", uint64_t(0))) << p;
        // A hit waited for its line's fill when it took longer than a plain hit.
        uint64_t plain = UINT64_MAX;
        for (uint64_t i = 0; i < L.rows("cache"); ++i)
            if (cc[i] == c && (kind[i] & 0x3f) == uint8_t(K::Hit)) plain = std::min(plain, cd[i] - ct[i]);
        EXPECT_EQ(count_if(L, "cache", [&](uint64_t i) { return cc[i] == c && (kind[i] & 0x3f) == uint8_t(K::Hit) && cd[i] - ct[i] > plain; }),
                  at(s, p + ".hits_waiting_for_fill").get<uint64_t>()) << p;
    }

    // Bus: bytes per stream and direction, transactions, latency and the per-us series.
    const uint8_t* bs = L.col<uint8_t>("bus", "stream");
    const uint8_t* bw = L.col<uint8_t>("bus", "write");
    const uint16_t* bb = L.col<uint16_t>("bus", "bytes");
    const uint64_t* ba = L.col<uint64_t>("bus", "arrival");
    const uint64_t* bst = L.col<uint64_t>("bus", "start");
    const uint64_t* bd = L.col<uint64_t>("bus", "done");
    const uint64_t nb = L.rows("bus");
    EXPECT_EQ(nb, s["memory"]["transactions"].get<uint64_t>());
    uint64_t bytes[3][2] = {}, total = 0, count[3][2] = {};
    double lat[3][2] = {};
    std::vector<uint64_t> series[3];
    const uint64_t bin = uint64_t(std::llround(s["memory"]["series"]["bin_ns"].get<double>() * 1000.0));  // ps
    const uint64_t frame_end = f.at("frame_end");
    for (uint64_t i = 0; i < nb; ++i) {
        bytes[bs[i]][bw[i]] += bb[i];
        total += bb[i];
        ++count[bs[i]][bw[i]];
        lat[bs[i]][bw[i]] += double(bd[i] - ba[i]) / 1000.0;
        const size_t k = size_t(bst[i] / bin);
        if (series[bs[i]].size() <= k) series[bs[i]].resize(k + 1, 0);
        series[bs[i]][k] += bb[i];
        ASSERT_TRUE(ba[i] <= bst[i] && bst[i] < bd[i] && bd[i] <= frame_end) << "bus row " << i;
    }
    for (int k = 0; k < 3; ++k) {
        for (int w = 0; w < 2; ++w) {
            const std::string p = std::string(names[k]) + (w ? "_write" : "_read");
            EXPECT_EQ(bytes[k][w], s["memory"]["bytes"][p].get<uint64_t>()) << p;
            const json& h = s["memory"]["latency"][p];
            EXPECT_EQ(count[k][w], h["count"].get<uint64_t>()) << p;
            if (count[k][w]) {
                EXPECT_NEAR(lat[k][w] / double(count[k][w]), h["mean_ns"].get<double>(), 1e-6 * (1 + h["mean_ns"].get<double>())) << p;
            }
        }
        EXPECT_EQ(series[k], s["memory"]["series"][std::string(names[k]) + "_bytes"].get<std::vector<uint64_t>>()) << names[k];
    }
    EXPECT_EQ(total, s["memory"]["bytes"]["total"].get<uint64_t>());

    // Tile accesses: HiZ decisions, depth tests.
    const uint8_t* dec = L.col<uint8_t>("tile", "decision");
    const uint8_t* flags = L.col<uint8_t>("tile", "flags");
    const uint64_t nt = L.rows("tile");
    EXPECT_EQ(nt, s["hiz"]["tiles_tested"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return dec[i] == uint8_t(stochz::CoarseDecision::Cull); }), s["hiz"]["tiles_culled"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return dec[i] == uint8_t(stochz::CoarseDecision::Pass); }), s["hiz"]["tiles_passed"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return dec[i] == uint8_t(stochz::CoarseDecision::Ambiguous); }), s["hiz"]["tiles_ambiguous"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return flags[i] & stochz::rec::kTileReachedDepthUnit; }), s["ztest"]["tiles"].get<uint64_t>());
    const std::vector<uint64_t> tested = L.u64("tile", "tested"), passed = L.u64("tile", "passed"), written = L.u64("tile", "written");
    uint64_t st = 0, sp = 0, sw = 0;
    for (uint64_t i = 0; i < nt; ++i) st += tested[i], sp += passed[i], sw += written[i];
    EXPECT_EQ(st, s["ztest"]["samples_tested"].get<uint64_t>());
    EXPECT_EQ(sp, s["ztest"]["samples_passed"].get<uint64_t>());
    EXPECT_EQ(sw, s["ztest"]["samples_written"].get<uint64_t>());
    if (s["ztest"].contains("tiles_loaded_compressed")) {
        EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return flags[i] & stochz::rec::kTileLoadedCompressed; }), s["ztest"]["tiles_loaded_compressed"].get<uint64_t>());
        EXPECT_EQ(count_if(L, "tile", [&](uint64_t i) { return flags[i] & stochz::rec::kTileStoredViaCodec; }), s["ztest"]["tiles_stored_via_codec"].get<uint64_t>());
    }

    // Feedback messages sent by the depth unit and applied (or dropped stale) by HiZ.
    using F = stochz::rec::FeedbackKind;
    const uint8_t* fk = L.col<uint8_t>("feedback", "kind");
    const uint32_t* fbm = L.col<uint32_t>("feedback", "coarse_before_max");
    const uint32_t* fam = L.col<uint32_t>("feedback", "coarse_after_max");
    auto nf = [&](F k) { return count_if(L, "feedback", [&](uint64_t i) { return fk[i] == uint8_t(k); }); };
    EXPECT_EQ(nf(F::Sent), s["ztest"]["feedback_sent"].get<uint64_t>());
    EXPECT_EQ(nf(F::Applied) + nf(F::TzSliceExact), s["hiz"]["feedback_applied"].get<uint64_t>());
    EXPECT_EQ(nf(F::Stale), s["hiz"]["feedback_stale"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "feedback", [&](uint64_t i) { return fk[i] == uint8_t(F::Applied) && fam[i] < fbm[i]; }),
              s["hiz"]["feedback_tightened"].get<uint64_t>());

    // Codec calls, and the end-of-frame survey.
    using C = stochz::rec::CodecKind;
    const uint8_t* kk = L.col<uint8_t>("codec", "kind");
    const uint8_t* kok = L.col<uint8_t>("codec", "ok");
    EXPECT_EQ(count_if(L, "codec", [&](uint64_t i) { return kk[i] != uint8_t(C::Decompress); }), s["codec"]["compress_calls"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "codec", [&](uint64_t i) { return kk[i] == uint8_t(C::Decompress); }), s["codec"]["decompress_calls"].get<uint64_t>());
    EXPECT_EQ(count_if(L, "codec", [&](uint64_t i) { return !kok[i]; }), s["codec"]["compress_failures"].get<uint64_t>());
    const uint8_t* fm = L.col<uint8_t>("final", "mode");
    const uint32_t* fs_ = L.col<uint32_t>("final", "stored_bytes");
    std::map<std::string, uint64_t> modes;
    uint64_t stored = 0;
    const auto mode_names = f.at("codec").at("mode_names").get<std::vector<std::string>>();
    for (uint64_t i = 0; i < L.rows("final"); ++i) {
        ++modes[fm[i] == stochz::rec::kModeClear ? "clear" : mode_names.at(fm[i] & 15)];
        stored += fs_[i];
    }
    EXPECT_EQ(stored, s["codec"]["stored_bytes"].get<uint64_t>());
    for (auto& [m, n] : modes) EXPECT_EQ(n, s["codec"]["tiles"][m].get<uint64_t>()) << m;

    // FORWARD and ZMASK change a coarse entry only at a tile's test: the entry
    // after each tile's last test is the final one in memory.
    const std::string hiz = f.at("hiz_algorithm");
    if (hiz == "forward" || hiz == "zmask") {
        const uint32_t* tile = L.col<uint32_t>("tile", "tile");
        const uint32_t* amin = L.col<uint32_t>("tile", "coarse_after_min");
        const uint32_t* amax = L.col<uint32_t>("tile", "coarse_after_max");
        std::vector<int64_t> last(L.rows("final"), -1);
        for (uint64_t i = 0; i < nt; ++i) last[tile[i]] = int64_t(i);
        const uint32_t* emin = L.col<uint32_t>("final", "coarse_min");
        const uint32_t* emax = L.col<uint32_t>("final", "coarse_max");
        for (size_t t = 0; t < last.size(); ++t)
            if (last[t] >= 0) {
                ASSERT_TRUE(amin[last[t]] == emin[t] && amax[last[t]] == emax[t]) << "tile " << t;
            }
    }

    // The written samples, replayed in log order from the clear value, are depth.bin.
    const json& tg = f.at("tile");
    const int W = f.at("width"), H = f.at("height"), spp = f.at("spp"), tw = tg.at("width"), th = tg.at("height"),
              n = tg.at("samples_per_pixel"), tx = tg.at("tiles_x"), ty = tg.at("tiles_y");
    const auto members = tg.at("members").get<std::vector<int>>();
    const int spt = tw * th * n, screen = tx * ty;
    std::vector<uint32_t> words(size_t(L.rows("final")) * spt, f.at("clear_word").get<uint32_t>());
    const uint32_t* tile = L.col<uint32_t>("tile", "tile");
    const uint64_t* sb = L.col<uint64_t>("tile", "samples_begin");
    const uint16_t* sc = L.col<uint16_t>("tile", "samples_count");
    const uint16_t* si = L.col<uint16_t>("samples", "index");
    const uint32_t* sv = L.col<uint32_t>("samples", "word");
    uint64_t next = 0;
    for (uint64_t i = 0; i < nt; ++i) {
        ASSERT_EQ(sb[i], next) << "samples of access " << i << " follow the previous access's";
        ASSERT_LE(sc[i], written[i]);
        for (uint64_t k = sb[i]; k < sb[i] + sc[i]; ++k) words[size_t(tile[i]) * spt + si[k]] = sv[k];
        next = sb[i] + sc[i];
    }
    EXPECT_EQ(next, L.rows("samples"));
    const std::string depth = slurp(R.out + "/depth.bin");
    ASSERT_EQ(depth.size(), size_t(W) * H * spp * 4);
    const auto* d = reinterpret_cast<const uint32_t*>(depth.data());
    uint64_t differ = 0;
    for (int py = 0; py < H; ++py)
        for (int px = 0; px < W; ++px)
            for (int sidx = 0; sidx < spp; ++sidx) {
                int g = 0, j = 0;
                for (int m = 0; m < spp; ++m)
                    if (members[size_t(m)] == sidx) g = m / n, j = m % n;
                const size_t t = size_t(g) * screen + size_t(py / th) * tx + size_t(px / tw);
                const size_t wi = size_t(((py % th) * tw + px % tw) * n + j);
                differ += words[t * spt + wi] != d[(size_t(py) * W + px) * spp + sidx];
            }
    EXPECT_EQ(differ, 0u) << "samples of depth.bin the log's replay does not give";
    fs::remove_all(R.out);
}

INSTANTIATE_TEST_SUITE_P(Configs, RecordAgrees, ::testing::ValuesIn(kConfigs),
                         [](const ::testing::TestParamInfo<Config>& i) { return std::string(i.param.name); });

// Everything the run reports, except its wall time and memory, is the same with --record.
TEST(Record, ChangesNoSimulatedFigure) {
    for (const char* args : {"", "--set hiz.algorithm=feedback --preset paper1_do_pre"}) {
        const std::string a = temp_dir("plain"), b = temp_dir("recorded");
        CliRun x = run_cli(std::string("run --quiet --out ") + a + " " + args, a);
        CliRun y = run_cli(std::string("run --quiet --record --out ") + b + " " + args, b);
        ASSERT_EQ(x.rc, 0) << x.err;
        ASSERT_EQ(y.rc, 0) << y.err;
        for (json* j : {&x.stats, &y.stats}) {
            (*j)["frame"].erase("wall_s");
            (*j)["frame"].erase("peak_rss_kb");
        }
        EXPECT_EQ(x.stats, y.stats) << "with " << args << ":\n" << json::diff(x.stats, y.stats).dump(1);
        EXPECT_EQ(slurp(a + "/depth.bin"), slurp(b + "/depth.bin"));
        EXPECT_FALSE(fs::exists(a + "/record.bin"));
        EXPECT_TRUE(fs::exists(b + "/record.bin"));
        fs::remove_all(a);
        fs::remove_all(b);
    }
}

// Recording issues no transaction on any link: a capture of a recorded run
// replays every block (docs/VERIFICATION.md) and the log is the same as without it.
TEST(Record, CapturedBesideARecordReplaysEveryBlock) {
    const std::string a = temp_dir("rec-cap"), b = temp_dir("rec-only");
    ASSERT_EQ(run_cli("run --quiet --record --capture all --out " + a).rc, 0);
    ASSERT_EQ(run_cli("run --quiet --record --out " + b).rc, 0);
    EXPECT_EQ(slurp(a + "/record.bin"), slurp(b + "/record.bin"));
    for (const char* block : {"frontend", "rasterizer", "hiz", "fragment_shader", "depth_unit", "codec", "depth_cache",
                              "hiz_cache", "tile_table_cache", "bus", "memory"}) {
        CliRun r = run_cli("replay --quiet --capture " + a + "/capture --block " + block);
        EXPECT_EQ(r.rc, 0) << block << ": " << r.err;
    }
    fs::remove_all(a);
    fs::remove_all(b);
}

TEST(Record, BadInputExitsTwoAndLeavesNothing) {
    const std::string out = temp_dir("bad");
    for (const char* mode : {"functional", "at"}) {
        CliRun r = run_cli(std::string("run --record --out ") + out + " --set timing.mode=" + mode);
        EXPECT_EQ(r.rc, 2) << mode;
        EXPECT_NE(r.err.find("--record"), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_FALSE(fs::exists(out)) << mode;
    }
    // view: no record, a truncated one, a compare run on another tile grid.
    const std::string plain = temp_dir("plain");
    ASSERT_EQ(run_cli("run --quiet --out " + plain).rc, 0);
    CliRun v = run_cli("view " + plain);
    EXPECT_EQ(v.rc, 2);
    EXPECT_NE(v.err.find("record.bin"), std::string::npos) << v.err;
    EXPECT_FALSE(fs::exists(plain + "/view"));
    const std::string a = temp_dir("a"), b = temp_dir("b");
    ASSERT_EQ(run_cli("run --quiet --record --out " + a).rc, 0);
    ASSERT_EQ(run_cli("run --quiet --record --out " + b + " --set raster.tile_width=4").rc, 0);
    CliRun c = run_cli("view " + a + " --compare " + b);
    EXPECT_EQ(c.rc, 2);
    EXPECT_NE(c.err.find("--compare needs the same grid"), std::string::npos) << c.err;
    EXPECT_FALSE(fs::exists(a + "/view"));
    fs::resize_file(b + "/record.bin", fs::file_size(b + "/record.bin") / 2);
    CliRun t = run_cli("view " + b);
    EXPECT_EQ(t.rc, 2);
    EXPECT_NE(t.err.find("record.bin"), std::string::npos) << t.err;
    EXPECT_EQ(std::count(t.err.begin(), t.err.end(), '\n'), 1) << t.err;
    EXPECT_FALSE(fs::exists(b + "/view"));
    CliRun u = run_cli("view");
    EXPECT_EQ(u.rc, 2);
    for (const auto& p : {plain, a, b}) fs::remove_all(p);
}

// A run that stalls (exit 1) leaves no log behind, in --out or in the temp directory.
TEST(Record, FailedRunLeavesNoLog) {
    const std::string tmp = temp_dir("tmpdir"), out = temp_dir("stall");
    fs::create_directories(tmp);
    // The log is written to TMPDIR while the frame runs.
    const std::string cmd = "TMPDIR=" + tmp + " " + std::string(STOCHZ_BINARY) + " run --record --quiet --out " + out +
                            " --set timing.debug_stall=bus >/dev/null 2>&1";
    const int st = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(st), 1);
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(fs::is_empty(tmp)) << "a partial record was left in " << tmp;
    fs::remove_all(tmp);
}

// The page needs nothing outside view/ and nothing from the network.
TEST(View, WritesASelfContainedPage) {
    Recorded R = record("", "view");
    ASSERT_EQ(R.run.rc, 0) << R.run.err;
    CliRun v = run_cli("view " + R.out);
    ASSERT_EQ(v.rc, 0) << v.err;
    const fs::path view = fs::path(R.out) / "view";
    ASSERT_TRUE(fs::exists(view / "index.html"));
    const std::string html = slurp((view / "index.html").string());
    EXPECT_NE(html.find("<script src=\"viewer.js\">"), std::string::npos);
    EXPECT_EQ(html.find("<!--STOCHZ_RUNS-->"), std::string::npos);
    size_t files = 0, hist = 0, res = 0;
    for (const auto& e : fs::recursive_directory_iterator(view)) {
        if (!e.is_regular_file()) continue;
        ++files;
        const std::string name = e.path().filename().string();
        hist += name.rfind("hist_", 0) == 0;
        res += name.rfind("res_", 0) == 0;
        const std::string text = slurp(e.path().string());
        for (const char* net : {"http://", "https://", "//cdn", "fetch(", "XMLHttpRequest"})
            EXPECT_EQ(text.find(net), std::string::npos) << e.path() << " mentions " << net;
    }
    // 40 x 23 tiles in 8 x 8 blocks; one residency segment at least.
    EXPECT_EQ(hist, 5u * 3u);
    EXPECT_GE(res, 1u);
    EXPECT_EQ(files, hist + res + 4u);  // + index.html, viewer.js, viewer.css, summary.js
    fs::remove_all(R.out);
}

// --serve answers on localhost with the files of view/ and nothing else.
TEST(View, ServeAnswersOnLocalhost) {
    Recorded R = record("", "serve");
    ASSERT_EQ(R.run.rc, 0) << R.run.err;
    const int port = 20000 + int(::getpid() % 20000);
    const pid_t child = ::fork();
    if (child == 0) {
        ::freopen("/dev/null", "w", stdout);
        ::execl(STOCHZ_BINARY, STOCHZ_BINARY, "view", R.out.c_str(), "--serve", "--port", std::to_string(port).c_str(), "--quiet",
                static_cast<char*>(nullptr));
        ::_exit(127);
    }
    auto get = [&](const std::string& path) {
        for (int attempt = 0; attempt < 200; ++attempt) {
            const int s = ::socket(AF_INET, SOCK_STREAM, 0);
            sockaddr_in sa{};
            sa.sin_family = AF_INET;
            sa.sin_port = htons(uint16_t(port));
            sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            if (::connect(s, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0) {
                const std::string req = "GET " + path + " HTTP/1.0\r\n\r\n";
                (void)!::send(s, req.data(), req.size(), 0);
                std::string resp;
                char buf[65536];
                for (ssize_t k; (k = ::recv(s, buf, sizeof buf, 0)) > 0;) resp.append(buf, size_t(k));
                ::close(s);
                return resp;
            }
            ::close(s);
            ::usleep(50000);
        }
        return std::string();
    };
    const std::string index = get("/");
    const std::string script = get("/data/a/summary.js");
    const std::string outside = get("/../record.bin");
    ::kill(child, SIGTERM);
    ::waitpid(child, nullptr, 0);
    const std::string want = slurp(R.out + "/view/index.html");
    ASSERT_NE(index.find("\r\n\r\n"), std::string::npos) << "no answer on port " << port;
    EXPECT_EQ(index.substr(0, 15), "HTTP/1.0 200 OK");
    EXPECT_EQ(index.substr(index.find("\r\n\r\n") + 4), want);
    EXPECT_NE(script.find("stochzData(\"a\",\"summary\""), std::string::npos);
    EXPECT_EQ(outside.substr(0, 12), "HTTP/1.0 404");
    fs::remove_all(R.out);
}

}  // namespace
