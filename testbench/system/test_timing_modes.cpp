// Timing modes and the timing machinery (docs/TIMING.md): the same depth
// buffer and bytes in every mode and quantum, the quantum rule, the stall
// watchdog, the queue-occupancy series, the VCD trace, `stochz bench`, and
// frame times that respond to bandwidth and latency in the right direction
// (directions and bounds, never hard-coded times).
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <sstream>

#include "testbench/system/cli_util.h"

using namespace stochz_test;
namespace fs = std::filesystem;

namespace {

CliRun run_scene(const std::string& scene, const std::string& extra, const std::string& more_flags = "") {
    std::string out = temp_dir("timing");
    CliRun r = run_cli("run --quiet --scene " + quote(scene_path(scene)) + " --out " + out + " " + more_flags + " " + extra,
                       out);
    fs::remove_all(out);
    return r;
}

const char* kSmall = "--set scene.width=480 --set scene.height=270 ";

double sim_ns(const CliRun& r) { return r.stats["frame"]["simulated_ns"].get<double>(); }

}  // namespace

TEST(TimingModes, SameDepthBufferAndBytesInEveryModeAndQuantum) {
    for (const char* scene : {"default.json", "chess_motion.json", "chess_defocus.json"}) {
        const std::string small = std::string(scene) == "default.json" ? "" : kSmall;
        CliRun f = run_scene(scene, small + "--set timing.mode=functional");
        ASSERT_EQ(f.rc, 0) << f.err;
        for (const char* lt : {"--set timing.quantum_ns=10", "--set timing.quantum_ns=1000",
                               "--set timing.quantum_ns=100000"}) {
            CliRun l = run_scene(scene, small + lt);
            ASSERT_EQ(l.rc, 0) << l.err;
            EXPECT_EQ(l.stats["depth_buffer"]["hash"], f.stats["depth_buffer"]["hash"]) << scene << " " << lt;
            EXPECT_EQ(l.stats["memory"]["bytes"], f.stats["memory"]["bytes"]) << scene << " " << lt;
            EXPECT_EQ(l.stats["memory"]["transactions"], f.stats["memory"]["transactions"]) << scene << " " << lt;
            EXPECT_GT(sim_ns(l), 0.0);
        }
    }
}

// timing.mode=at runs the functional cores in program order and times what
// they recorded on the AT blocks: the depth buffer, every byte and every
// transaction must be the functional run's, for every cache organisation,
// codec placement and HiZ algorithm (feedback aside: culling follows timing).
TEST(TimingModes, ApproximatelyTimedGivesTheFunctionalBuffersAndBytes) {
    struct Case { const char* scene; const char* sets; };
    const Case cases[] = {
        {"default.json", ""},
        {"chess_motion.json", kSmall},
        {"chess_defocus.json", kSmall},
        {"render_flow.json", ""},
        {"default.json", "--preset paper1_do_pre "},
        {"default.json", "--preset paper1_hybrid "},
        {"default.json", "--preset paper1_combined_post "},
        {"default.json", "--preset paper4_packed_zmask "},
        {"chess_motion.json", "--set scene.width=240 --set scene.height=135 --set hiz.algorithm=tzslice "},
        {"default.json", "--set cache.depth.line_bytes=256 --set memory.transaction_bytes=32 --set memory.model=gddr6_16g "},
        {"default.json", "--set memory.bus_queue_depth=64 --set memory.model=lpddr4_3200 "},
    };
    for (const Case& c : cases) {
        CliRun f = run_scene(c.scene, std::string(c.sets) + "--set timing.mode=functional");
        CliRun a = run_scene(c.scene, std::string(c.sets) + "--set timing.mode=at");
        ASSERT_EQ(f.rc, 0) << f.err;
        ASSERT_EQ(a.rc, 0) << c.scene << " " << c.sets << a.err;
        EXPECT_EQ(a.stats["depth_buffer"]["hash"], f.stats["depth_buffer"]["hash"]) << c.scene << " " << c.sets;
        EXPECT_EQ(a.stats["memory"]["bytes"], f.stats["memory"]["bytes"]) << c.scene << " " << c.sets;
        EXPECT_EQ(a.stats["memory"]["transactions"], f.stats["memory"]["transactions"]) << c.scene << " " << c.sets;
        EXPECT_GT(sim_ns(a), 0.0);
        // Every access the functional caches served went through an AT cache port.
        for (const char* k : {"depth", "tile_table", "hiz"}) {
            const uint64_t fn = a.stats["cache"][k]["hits"].get<uint64_t>() + a.stats["cache"][k]["misses"].get<uint64_t>();
            // (a post-cache codec's header access inside a depth-cache miss folds into that miss)
            EXPECT_GE(a.stats["at"]["cache"][k]["accesses"].get<uint64_t>() +
                          a.stats["at"]["cache"][k]["folded_into_outer_access"].get<uint64_t>(),
                      fn) << k << " (flush adds write-backs)";
        }
        EXPECT_EQ(a.stats["at"]["hiz"]["tiles"], a.stats["hiz"]["tiles_tested"]);
    }
}

// Two timing implementations that share no timing code: with one tile in
// flight nothing overlaps, so LT's booked times and AT's event-driven times
// must agree closely; with overlap AT is the reference LT is measured against
// (docs/PERFORMANCE.md). AT's frame time responds to latency and bandwidth.
TEST(TimingModes, ApproximatelyTimedAgreesWithLtWithoutOverlapAndRespondsToMemory) {
    CliRun lt1 = run_scene("default.json", "--set ztest.tiles_in_flight=1");
    CliRun at1 = run_scene("default.json", "--set ztest.tiles_in_flight=1 --set timing.mode=at");
    ASSERT_EQ(lt1.rc, 0) << lt1.err;
    ASSERT_EQ(at1.rc, 0) << at1.err;
    EXPECT_NEAR(sim_ns(lt1) / sim_ns(at1), 1.0, 0.01) << sim_ns(lt1) << " vs " << sim_ns(at1);
    CliRun lt = run_scene("default.json", "");
    CliRun at = run_scene("default.json", "--set timing.mode=at");
    ASSERT_EQ(at.rc, 0) << at.err;
    EXPECT_NEAR(sim_ns(lt) / sim_ns(at), 1.0, 0.02) << "issue 6's target: LT within 2% of AT (0.3% measured)";
    EXPECT_LT(sim_ns(at), sim_ns(at1)) << "tiles in flight overlap their fetches";
    CliRun slow = run_scene("default.json", "--set timing.mode=at --set memory.latency_ns=400");
    CliRun narrow = run_scene("default.json", "--set timing.mode=at --set memory.bytes_per_cycle=2");
    EXPECT_GT(sim_ns(slow), sim_ns(at));
    EXPECT_GT(sim_ns(narrow), sim_ns(at));
    EXPECT_EQ(slow.stats["memory"]["bytes"], at.stats["memory"]["bytes"]);
    // The AT bus measures its own time: busy = transactions x slot, the series sums to the bytes.
    const double slot_ns = 2.0;  // 64 B at 32 B a cycle, 1000 MHz
    EXPECT_DOUBLE_EQ(at.stats["memory"]["bus_busy_ns"].get<double>(),
                     at.stats["memory"]["transactions"].get<double>() * slot_ns);
    double series = 0;
    for (const char* k : {"depth_bytes", "hiz_bytes", "tile_table_bytes"})
        for (auto& v : at.stats["memory"]["series"][k]) series += v.get<double>();
    EXPECT_EQ(series, at.stats["memory"]["bytes"]["total"].get<double>());
    EXPECT_LE(at.stats["memory"]["series"]["depth_bytes"].size() * 1000.0, sim_ns(at) + 1000.0);
}

// Feedback in AT arrives at simulated time: with a very long feedback
// latency fewer messages land in time, so HiZ culls less; the buffer stays.
TEST(TimingModes, ApproximatelyTimedFeedbackFollowsSimulatedTime) {
    CliRun near = run_scene("default.json", "--set timing.mode=at --set hiz.algorithm=feedback --set hiz.feedback_latency_ns=10");
    CliRun far = run_scene("default.json", "--set timing.mode=at --set hiz.algorithm=feedback --set hiz.feedback_latency_ns=100000");
    CliRun inst = run_scene("default.json", "--set timing.mode=at --set hiz.algorithm=instant_feedback");
    ASSERT_EQ(near.rc, 0) << near.err;
    ASSERT_EQ(far.rc, 0) << far.err;
    EXPECT_EQ(near.stats["depth_buffer"]["hash"], far.stats["depth_buffer"]["hash"]);
    EXPECT_EQ(near.stats["depth_buffer"]["hash"], inst.stats["depth_buffer"]["hash"]);
    EXPECT_GT(near.stats["hiz"]["feedback_applied"].get<uint64_t>(), far.stats["hiz"]["feedback_applied"].get<uint64_t>());
    EXPECT_GE(inst.stats["hiz"]["tiles_culled"].get<uint64_t>(), far.stats["hiz"]["tiles_culled"].get<uint64_t>());
}

// The quantum may not exceed the shortest loop closed through simulated
// time: feedback latency + the HiZ test (latency_cycles) + one depth-unit cycle.
TEST(TimingModes, QuantumRule) {
    auto run = [](const std::string& sets) { return run_scene("default.json", sets); };
    // Defaults: 100 ns + (4 + 1) cycles at 1000 MHz = 105 ns.
    CliRun too_large = run("--set hiz.algorithm=feedback --set timing.quantum_ns=1000");
    EXPECT_EQ(too_large.rc, 2);
    EXPECT_NE(too_large.err.find("timing.quantum_ns"), std::string::npos) << too_large.err;
    EXPECT_EQ(too_large.err.find('\n'), too_large.err.size() - 1) << "one line: " << too_large.err;
    EXPECT_NE(too_large.err.find("105"), std::string::npos) << "names the loop latency: " << too_large.err;
    // Just above and at the bound, with the HiZ latency and clock taken into account.
    EXPECT_EQ(run("--set hiz.algorithm=feedback --set timing.quantum_ns=105.5").rc, 2);
    EXPECT_EQ(run("--set hiz.algorithm=feedback --set timing.quantum_ns=105").rc, 0);
    EXPECT_EQ(run("--set hiz.algorithm=feedback --set hiz.latency_cycles=10 --set timing.clock_mhz=500 "
                  "--set timing.quantum_ns=122").rc, 0);  // 100 + 11 x 2 ns
    EXPECT_EQ(run("--set hiz.algorithm=feedback --set hiz.latency_cycles=10 --set timing.clock_mhz=500 "
                  "--set timing.quantum_ns=123").rc, 2);
    // Asked for explicitly: allowed.
    CliRun allowed = run("--set hiz.algorithm=feedback --set timing.quantum_ns=1000 --set timing.allow_large_quantum=true");
    ASSERT_EQ(allowed.rc, 0) << allowed.err;
    EXPECT_EQ(allowed.stats["config"]["timing"]["quantum_ns"].get<double>(), 1000.0);
    // No quantum given: the default is lowered to the loop, and stats.json says so.
    CliRun dflt = run("--set hiz.algorithm=feedback");
    ASSERT_EQ(dflt.rc, 0) << dflt.err;
    EXPECT_DOUBLE_EQ(dflt.stats["config"]["timing"]["quantum_ns"].get<double>(), 105.0);
    // ... and never raised: a long loop keeps the 1 us default.
    CliRun longloop = run("--set hiz.algorithm=feedback --set hiz.feedback_latency_ns=3000");
    ASSERT_EQ(longloop.rc, 0) << longloop.err;
    EXPECT_EQ(longloop.stats["config"]["timing"]["quantum_ns"].get<double>(), 1000.0);
    // No loop closes through time without timed feedback; functional has no quantum.
    EXPECT_EQ(run("--set hiz.algorithm=forward --set timing.quantum_ns=1000000").rc, 0);
    EXPECT_EQ(run("--set hiz.algorithm=instant_feedback --set timing.quantum_ns=1000000").rc, 0);
    EXPECT_EQ(run("--set hiz.algorithm=feedback --set timing.mode=functional --set timing.quantum_ns=1000000").rc, 0);
    // The auto-lowered quantum gives the same result as an explicit large one (the loop is
    // computed in the call chain here), so the rule costs wall time, not accuracy.
    EXPECT_EQ(dflt.stats["depth_buffer"]["hash"], allowed.stats["depth_buffer"]["hash"]);
    EXPECT_EQ(dflt.stats["hiz"]["tiles_culled"], allowed.stats["hiz"]["tiles_culled"]);
}

// Waiting for work already scheduled in the future is not a stall: with a
// very slow memory the front end's next triangle is accepted microseconds
// ahead, and the run must finish even with a 100 ns stall bound.
TEST(TimingModes, WatchdogIgnoresScheduledWaits) {
    CliRun r = run_scene("default.json", "--set timing.stall_ns=100 --set timing.quantum_ns=10 "
                                         "--set memory.bytes_per_cycle=1 --set memory.latency_ns=5000");
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_GT(sim_ns(r), 1e5) << "a frame much longer than the stall bound";
}

TEST(TimingModes, TimingKeysAreRangeChecked) {
    for (const char* bad : {"timing.stall_ns=0", "timing.watchdog_ms=-1", "timing.watchdog_sim_ns=-1",
                            "timing.series_bin_ns=0.5", "timing.debug_stall=depth_unit", "timing.allow_large_quantum=1",
                            "timing.bus_order_check=yes"}) {
        std::string out = temp_dir("badtiming");
        CliRun r = run_cli(std::string("run --quiet --set ") + bad + " --out " + out, out);
        EXPECT_EQ(r.rc, 2) << bad << ": " << r.err;
        const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
        EXPECT_NE(r.err.find(key), std::string::npos) << bad << ": " << r.err;
        EXPECT_FALSE(fs::exists(out));
    }
}

// A stalled block must end the run with exit 1 and a message naming it, quickly.
TEST(TimingModes, WatchdogNamesTheBlockedModule) {
    struct Case { std::string sets, must_name, reason; };
    const std::vector<Case> cases = {
        {"--set timing.debug_stall=rasterizer", "rasterizer", "no progress"},
        {"--set timing.debug_stall=rasterizer --set timing.mode=functional", "rasterizer", "no progress"},
        {"--set timing.debug_stall=bus", "bus", "no progress"},
        {"--set timing.debug_stall=rasterizer --set timing.mode=at", "rasterizer", "no progress"},
        {"--set timing.debug_stall=bus --set timing.mode=at", "blocked: bus", "no progress"},
        {"--set timing.watchdog_sim_ns=10000", "timing.watchdog_sim_ns", "simulated time"},
        {"--set timing.debug_stall=rasterizer_spin --set timing.watchdog_ms=300", "rasterizer", "timing.watchdog_ms"},
    };
    for (const auto& c : cases) {
        std::string out = temp_dir("stall");
        auto t0 = std::chrono::steady_clock::now();
        CliRun r = run_cli("run --quiet --out " + out + " " + c.sets, out);
        double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_EQ(r.rc, 1) << c.sets << ": " << r.err;
        EXPECT_NE(r.err.find("stall"), std::string::npos) << c.sets << ": " << r.err;
        EXPECT_NE(r.err.find(c.must_name), std::string::npos) << c.sets << ": " << r.err;
        EXPECT_NE(r.err.find(c.reason), std::string::npos) << c.sets << ": " << r.err;
        EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(out + "/stats.json")) << "a stalled frame writes no results";
        EXPECT_LT(wall, 20.0) << c.sets;
        fs::remove_all(out);
    }
    // The blocked-module message comes from the block itself, not a guess.
    std::string out = temp_dir("stall");
    CliRun r = run_cli("run --quiet --out " + out + " --set timing.debug_stall=bus", out);
    EXPECT_NE(r.err.find("blocked: bus"), std::string::npos) << r.err;
    fs::remove_all(out);
}

TEST(TimingModes, QueueOccupancySeries) {
    auto series = [](const std::string& sets) {
        CliRun r = run_scene("large_terrain.json", kSmall + sets);
        EXPECT_EQ(r.rc, 0) << r.err;
        return r.stats;
    };
    auto s8 = series("");
    const auto& q = s8["series"]["queue"];
    const double bin = q["bin_ns"].get<double>();
    EXPECT_EQ(bin, 1000.0);
    const double frame = s8["frame"]["simulated_ns"].get<double>();
    auto max_of = [](const nlohmann::json& v) {
        double m = 0;
        for (auto& x : v) m = std::max(m, x.get<double>());
        return m;
    };
    for (const char* k : {"rasterizer_fifo", "depth_unit_tiles_in_flight", "bus"}) {
        ASSERT_TRUE(q.contains(k)) << k;
        const auto& v = q[k];
        EXPECT_GT(v.size(), 0u) << k;
        EXPECT_LE(double(v.size() - 1) * bin, frame) << k << ": no bin starts after the frame";
        for (auto& x : v) EXPECT_GE(x.get<double>(), 0.0) << k;
    }
    // Mean occupancy never exceeds the structure's capacity.
    EXPECT_LE(max_of(q["rasterizer_fifo"]), s8["config"]["raster"]["fifo_depth"].get<double>());
    EXPECT_LE(max_of(q["depth_unit_tiles_in_flight"]), s8["config"]["ztest"]["tiles_in_flight"].get<double>() + 1e-9);
    EXPECT_GT(max_of(q["depth_unit_tiles_in_flight"]), 1.0) << "tiles overlap with 8 in flight";
    auto s1 = series("--set ztest.tiles_in_flight=1");
    EXPECT_LE(max_of(s1["series"]["queue"]["depth_unit_tiles_in_flight"]), 1.0 + 1e-9);
    // A narrow bus queues more requests on average.
    auto narrow = series("--set memory.bytes_per_cycle=2");
    auto mean = [](const nlohmann::json& v) {
        double s = 0;
        for (auto& x : v) s += x.get<double>();
        return v.empty() ? 0.0 : s / double(v.size());
    };
    EXPECT_GT(mean(narrow["series"]["queue"]["bus"]), mean(q["bus"]));
    // Functional runs have no time, so no series.
    CliRun f = run_scene("default.json", "--set timing.mode=functional");
    EXPECT_FALSE(f.stats.contains("series")) << f.stats.dump().substr(0, 200);
}

// trace.vcd parses as VCD: header, one $var per signal, increasing
// timestamps, well-formed values; the bus byte counters end at stats.json's bytes.
namespace {
void check_vcd(const std::string& sets) {
    std::string out = temp_dir("vcd");
    CliRun r = run_cli("run --quiet --trace vcd " + sets + " --out " + out, out);
    ASSERT_EQ(r.rc, 0) << r.err;
    std::istringstream in(slurp(out + "/trace.vcd"));
    std::string line;
    bool timescale = false, enddefs = false;
    std::map<std::string, std::string> var_of;  // id -> name
    std::map<std::string, int> width;
    int depth = 0;
    while (std::getline(in, line)) {
        std::istringstream w(line);
        std::string kw;
        w >> kw;
        if (kw == "$timescale") timescale = line.find("ps") != std::string::npos || line.find("fs") != std::string::npos;
        if (kw == "$scope") ++depth;
        if (kw == "$upscope") --depth;
        if (kw == "$var") {
            std::string type, id, name, end;
            int bits;
            w >> type >> bits >> id >> name >> end;
            EXPECT_EQ(end, "$end") << line;
            EXPECT_TRUE(type == "wire" || type == "integer") << line;
            EXPECT_EQ(var_of.count(id), 0u) << "duplicate id " << line;
            var_of[id] = name;
            width[id] = bits;
        }
        if (kw == "$enddefinitions") { enddefs = true; break; }
    }
    ASSERT_TRUE(timescale);
    ASSERT_TRUE(enddefs);
    EXPECT_EQ(depth, 0) << "balanced $scope/$upscope";
    for (const char* n : {"queue", "busy", "bytes_depth", "bytes_hiz", "bytes_tile_table", "tiles_in_flight", "fifo"}) {
        bool found = false;
        for (auto& kv : var_of) found = found || kv.second == n;
        EXPECT_TRUE(found) << n;
    }
    long long last_t = -1;
    size_t changes = 0;
    std::map<std::string, unsigned long long> value;
    while (std::getline(in, line)) {
        if (line.empty() || line == "$dumpvars" || line == "$end") continue;
        if (line[0] == '#') {
            long long t = std::stoll(line.substr(1));
            EXPECT_GT(t, last_t) << "timestamps increase";
            last_t = t;
            continue;
        }
        ++changes;
        std::string id;
        unsigned long long v;
        if (line[0] == 'b') {
            auto sp = line.find(' ');
            ASSERT_NE(sp, std::string::npos) << line;
            std::string bits = line.substr(1, sp - 1);
            ASSERT_EQ(bits.find_first_not_of("01"), std::string::npos) << line;
            ASSERT_LE(int(bits.size()), width[line.substr(sp + 1)]) << line;
            v = std::stoull(bits, nullptr, 2);
            id = line.substr(sp + 1);
        } else {
            ASSERT_TRUE(line[0] == '0' || line[0] == '1') << line;
            id = line.substr(1);
            v = (unsigned long long)(line[0] - '0');
            EXPECT_EQ(width[id], 1) << line;
        }
        ASSERT_EQ(var_of.count(id), 1u) << "undeclared id: " << line;
        value[id] = v;
    }
    EXPECT_GT(changes, 100u);
    EXPECT_GT(last_t, 0);
    // Final levels are 0 (everything retired); byte counters equal the bus's bytes per stream.
    const auto& b = r.stats["memory"]["bytes"];
    for (auto& kv : var_of) {
        const std::string& n = kv.second;
        if (n == "bytes_depth")
            EXPECT_EQ(value[kv.first], b["depth_read"].get<uint64_t>() + b["depth_write"].get<uint64_t>());
        else if (n == "bytes_hiz")
            EXPECT_EQ(value[kv.first], b["hiz_read"].get<uint64_t>() + b["hiz_write"].get<uint64_t>());
        else if (n == "bytes_tile_table")
            EXPECT_EQ(value[kv.first], b["tile_table_read"].get<uint64_t>() + b["tile_table_write"].get<uint64_t>());
        else
            EXPECT_EQ(value[kv.first], 0u) << n << " ends at 0";
    }
    // The last change is no later than the end of the frame (ps).
    EXPECT_LE(double(last_t), r.stats["frame"]["simulated_ns"].get<double>() * 1000.0 + 0.5);
    fs::remove_all(out);
    // Functional runs have no time to trace.
    std::string out2 = temp_dir("vcd");
    CliRun f = run_cli("run --quiet --trace vcd --set timing.mode=functional --out " + out2, out2);
    EXPECT_EQ(f.rc, 2);
    fs::remove_all(out2);
}
}  // namespace

TEST(TimingModes, VcdTraceParsesAndAgreesWithStats) { check_vcd(""); }
// The AT blocks (tlm/at_bus.h, tlm/at_pipeline.h) write the same signals.
TEST(TimingModes, VcdTraceParsesAndAgreesWithStatsInAt) { check_vcd("--set timing.mode=at"); }

TEST(TimingModes, BenchRunsEveryModeAsChildProcesses) {
    std::string out = temp_dir("bench");
    CliRun r = run_cli("bench --quiet --scene " + quote(scene_path("default.json")) + " --quanta 10,1000 --out " + out);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("frame_err%"), std::string::npos) << r.out;
    auto j = nlohmann::json::parse(slurp(out + "/bench.json"));
    EXPECT_EQ(j["hiz_algorithm"], "feedback");
    EXPECT_TRUE(j["same_depth_buffer_hash"].get<bool>());
    ASSERT_EQ(j["runs"].size(), 4u);
    EXPECT_EQ(j["runs"][0]["mode"], "functional");
    EXPECT_EQ(j["runs"][1]["quantum_ns"].get<double>(), 10.0);
    EXPECT_EQ(j["runs"][2]["quantum_ns"].get<double>(), 1000.0);
    EXPECT_EQ(j["runs"][3]["mode"], "at");
    EXPECT_EQ(j["reference"], "at");
    EXPECT_EQ(j["runs"][3]["frame_time_error_pct"].get<double>(), 0.0) << "the reference against itself";
    // LT's error against AT is a measurement, not zero; bounded here so a broken mode shows.
    EXPECT_LT(std::fabs(j["runs"][1]["frame_time_error_pct"].get<double>()), 10.0);
    for (auto& run : j["runs"]) {
        EXPECT_GT(run["wall_s"].get<double>(), 0.0);
        EXPECT_EQ(run["hash"], j["runs"][0]["hash"]);
        // Each child's own stats.json is kept.
        EXPECT_TRUE(fs::exists(out + "/" + run["name"].get<std::string>() + "/stats.json"));
    }
    EXPECT_GT(j["runs"][2]["simulated_ns"].get<double>(), 0.0);
    // The 1 us run was allowed past the quantum rule (105 ns loop) by the bench itself.
    auto st = nlohmann::json::parse(slurp(out + "/lt_q1000/stats.json"));
    EXPECT_EQ(st["config"]["timing"]["quantum_ns"].get<double>(), 1000.0);
    std::string svg = slurp(out + "/bench.svg");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    EXPECT_NE(svg.find("polyline"), std::string::npos);
    fs::remove_all(out);
    CliRun bad = run_cli("bench --quanta 10,abc --out " + out);
    EXPECT_EQ(bad.rc, 2);
    EXPECT_NE(bad.err.find("--quanta"), std::string::npos) << bad.err;
    CliRun badscene = run_cli("bench --scene /nonexistent.json --quanta 10 --out " + out);
    EXPECT_EQ(badscene.rc, 2) << badscene.err;
    EXPECT_NE(badscene.err.find("/nonexistent.json"), std::string::npos) << badscene.err;
    fs::remove_all(out);
}

// A bandwidth-bound configuration: the bus saturates (busy fraction near 1),
// the frame time grows as bytes_per_cycle falls, and never beats the bytes
// moved divided by the bus bandwidth.
TEST(TimingModes, BandwidthBoundFrameSaturatesTheBus) {
    double prev = 0;
    for (int bpc : {32, 4, 2, 1}) {
        CliRun r = run_scene("large_terrain.json", kSmall + std::string("--set timing.bus_order_check=true --set memory.bytes_per_cycle=") +
                                                       std::to_string(bpc));
        ASSERT_EQ(r.rc, 0) << r.err;
        const double t = sim_ns(r);
        EXPECT_GT(t, prev) << bpc << " bytes/cycle";
        prev = t;
        // Each 64-byte transaction takes ceil(64 / bpc) cycles of the 1000 MHz memory clock.
        const double slot_ns = double((64 + bpc - 1) / bpc);
        const double transfer_ns = r.stats["memory"]["transactions"].get<double>() * slot_ns;
        EXPECT_GE(t, transfer_ns) << bpc;
        EXPECT_DOUBLE_EQ(r.stats["memory"]["bus_busy_ns"].get<double>(), transfer_ns) << bpc;
        const double busy = r.stats["memory"]["bus_busy_ns"].get<double>() / t;
        if (bpc == 32) { EXPECT_LT(busy, 0.5) << "the default bus is not the bottleneck"; }
        // The same arrivals served in time order (AtMemoryBus's rule) are work-conserving:
        // with equal slots no schedule waits less in total or ends earlier than that.
        const auto& o = r.stats["memory"]["bus_order"];
        EXPECT_GE(o["mean_wait_ns_booked"].get<double>() + 1e-9, o["mean_wait_ns_time_ordered"].get<double>()) << bpc;
        EXPECT_LE(o["last_slot_end_ns_time_ordered"].get<double>(), o["last_slot_end_ns_booked"].get<double>()) << bpc;
        EXPECT_GT(o["out_of_order"].get<uint64_t>(), 0u) << "decoupled blocks reach the bus out of time order";
        EXPECT_LE(o["last_slot_end_ns_booked"].get<double>(), t);
        if (bpc == 1) { EXPECT_GT(busy, 0.6); }
    }
    // Without memory latency the HiZ unit's in-order cache misses stop
    // throttling the stream and the bus is the only limit: busy ~93% measured.
    CliRun sat = run_scene("large_terrain.json", kSmall + std::string("--set memory.bytes_per_cycle=1 --set memory.latency_ns=0"));
    ASSERT_EQ(sat.rc, 0) << sat.err;
    EXPECT_GT(sat.stats["memory"]["bus_busy_ns"].get<double>() / sim_ns(sat), 0.85) << "saturated bus";
    // ... and the per-microsecond bytes reach the bus's capacity (1000 B a bin, +1 transaction
    // for a slot starting at the bin's end).
    double peak = 0;
    const auto& ser = sat.stats["memory"]["series"];
    for (size_t i = 0; i < ser["depth_bytes"].size(); ++i) {
        double b = ser["depth_bytes"][i].get<double>();
        if (i < ser["hiz_bytes"].size()) b += ser["hiz_bytes"][i].get<double>();
        if (i < ser["tile_table_bytes"].size()) b += ser["tile_table_bytes"][i].get<double>();
        peak = std::max(peak, b);
    }
    EXPECT_GE(peak, 960.0);
    EXPECT_LE(peak, 1000.0 + 64.0);
}

// A latency-bound configuration (one tile in flight): halving the memory
// latency shortens the frame, and by more than with eight tiles in flight,
// whose overlapping fetches hide latency.
TEST(TimingModes, LatencyBoundFrameRespondsToLatency) {
    auto t = [](int tif, int lat) {
        CliRun r = run_scene("large_terrain.json", kSmall + std::string("--set ztest.tiles_in_flight=") + std::to_string(tif) +
                                                       " --set memory.latency_ns=" + std::to_string(lat));
        EXPECT_EQ(r.rc, 0) << r.err;
        return sim_ns(r);
    };
    const double one_slow = t(1, 400), one_fast = t(1, 200), eight_slow = t(8, 400), eight_fast = t(8, 200);
    EXPECT_LT(one_fast, one_slow);
    EXPECT_LE(eight_fast, eight_slow);
    EXPECT_LT(eight_slow, one_slow) << "overlap hides latency";
    EXPECT_GT(one_slow - one_fast, eight_slow - eight_fast) << "one tile in flight is more latency-bound";
    // With the DRAM model too: one tile in flight on a slow DDR4 part is slower than HBM2's.
    CliRun ddr = run_scene("large_terrain.json", kSmall + std::string("--set ztest.tiles_in_flight=1 --set memory.model=ddr4_2400"));
    CliRun hbm = run_scene("large_terrain.json", kSmall + std::string("--set ztest.tiles_in_flight=1 --set memory.model=hbm2"));
    ASSERT_EQ(ddr.rc, 0) << ddr.err;
    ASSERT_EQ(hbm.rc, 0) << hbm.err;
    EXPECT_EQ(ddr.stats["depth_buffer"]["hash"], hbm.stats["depth_buffer"]["hash"]);
    EXPECT_EQ(ddr.stats["memory"]["bytes"], hbm.stats["memory"]["bytes"]);
    EXPECT_GT(ddr.stats["memory"]["dram"]["mean_latency_ns"].get<double>(), 0.0);
    EXPECT_NE(sim_ns(ddr), sim_ns(hbm)) << "the DRAM part's timing reaches the frame time";
}
