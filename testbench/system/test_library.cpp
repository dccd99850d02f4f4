// stochz as a SystemC library (docs/LIBRARY.md), used as a user would: the
// public headers (<stochz/...>), an sc_main of our own, and the CLI run in
// separate processes as the independent side of each comparison (SystemC
// elaborates once a process, so every test here is its own process).
//   - the built-in MemorySystem through the public API gives the CLI's depth
//     buffer hash, simulated frame time and bytes, exactly (LT, AT, DRAM, a
//     pre-cache codec, motion blur)
//   - a memory written here with twice the latency: a longer frame, the same
//     hash (LT, and AT through the socket's four-phase conversion)
//   - two pipelines sharing one bus and memory: each frame bit-identical to
//     the CLI's single-pipeline frame and longer; the bus carried both
//   - a frame sequence of an animation: the hashes of separate CLI runs of
//     each frame, frames back to back; the same frame three times: the same
//     per-frame stats each time (nothing leaks from one frame to the next)
//   - a front end of our own on triangles_in, replaying the CLI's
//     triangles.bin: the CLI's hash (LT b_transport, AT four phases); bad
//     payloads get the base protocol's error responses
//   - bad options are InputErrors; a memory too small for the footprint is a
//     clear error, not a crash
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <ostream>
#include <set>

#include <stochz/stochz.h>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "testbench/system/cli_util.h"

using namespace stochz;
using namespace stochz_test;
using sc_core::SC_NS;
using sc_core::sc_time;

namespace {

// A memory of a user's own: bytes and a fixed latency per access (as examples/own_memory).
struct FixedLatencyMemory : sc_core::sc_module {
    tlm_utils::simple_target_socket<FixedLatencyMemory> target;
    FixedLatencyMemory(sc_core::sc_module_name n, uint64_t bytes, sc_time latency)
        : sc_module(n), target("target"), store(bytes, 0), latency(latency) {
        target.register_b_transport(this, &FixedLatencyMemory::b_transport);
        target.register_transport_dbg(this, &FixedLatencyMemory::transport_dbg);
    }
    bool in_range(const tlm::tlm_generic_payload& gp) const {
        const uint64_t a = gp.get_address(), n = gp.get_data_length();
        return a + n <= store.size() && a + n >= a;
    }
    void copy(tlm::tlm_generic_payload& gp) {
        if (gp.is_read()) std::memcpy(gp.get_data_ptr(), &store[gp.get_address()], gp.get_data_length());
        else if (gp.is_write()) std::memcpy(&store[gp.get_address()], gp.get_data_ptr(), gp.get_data_length());
    }
    void b_transport(tlm::tlm_generic_payload& gp, sc_time& delay) {
        if (gp.get_command() == tlm::TLM_IGNORE_COMMAND) return gp.set_response_status(tlm::TLM_OK_RESPONSE);
        if (!in_range(gp)) return gp.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
        if (gp.get_extension<TimingOnly>()) ++timing_only;
        else copy(gp);
        ++accesses;
        delay += latency;
        gp.set_response_status(tlm::TLM_OK_RESPONSE);
    }
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp) {
        if (!in_range(gp)) return 0;
        copy(gp);
        return gp.get_data_length();
    }
    std::vector<uint8_t> store;
    sc_time latency;
    uint64_t accesses = 0, timing_only = 0;
};

PipelineOptions options_for(const Scene& s, uint64_t base = 0) {
    PipelineOptions o;
    o.width = s.width;
    o.height = s.height;
    o.memory_base = base;
    return o;
}

std::string sets_args(const std::vector<std::string>& sets) {
    std::string a;
    for (const auto& s : sets) a += " --set " + s;
    return a;
}

CliRun cli(const std::string& scene, const std::vector<std::string>& sets, const std::string& extra = "") {
    const std::string out = temp_dir("lib");
    CliRun r = run_cli("run --quiet --out " + out + (scene.empty() ? "" : " --scene " + quote(scene)) + extra +
                           sets_args(sets),
                       out);
    EXPECT_EQ(r.rc, 0) << r.err;
    if (r.rc == 0 && extra.find("--dump") != std::string::npos) r.out = out;  // keep the outputs
    else std::filesystem::remove_all(out);
    return r;
}

double ns(const CliRun& r) { return r.stats["frame"]["simulated_ns"].get<double>(); }
std::string hash(const CliRun& r) { return r.stats["depth_buffer"]["hash"].get<std::string>(); }

struct Case {
    const char* name;
    const char* scene;  // scenes/ file, or "" for the embedded default
    const char* preset;
    std::vector<std::string> sets;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class LibraryBuiltIn : public ::testing::TestWithParam<Case> {};

TEST_P(LibraryBuiltIn, GivesTheCliHashFrameTimeAndBytes) {
    const Case& c = GetParam();
    const std::string file = *c.scene ? scene_path(c.scene) : "";
    const CliRun r = cli(file, c.sets, *c.preset ? std::string(" --preset ") + c.preset : "");
    ASSERT_EQ(r.rc, 0);
    const ResolvedConfig rc = resolve_config(c.preset, "", c.sets);
    const Scene scene = resolve_scene_size(file.empty() ? default_scene() : load_scene_file(file), rc.cfg);
    DepthPipeline gpu("gpu", rc.cfg, options_for(scene));
    MemorySystem mem("mem", rc.cfg, gpu.memory_end());
    gpu.memory.bind(mem.target);
    gpu.render(scene);
    sc_core::sc_start();
    ASSERT_TRUE(gpu.finished()) << gpu.stall_message();
    const FrameResult& f = gpu.frames().at(0);
    EXPECT_EQ(f.hash, hash(r));
    EXPECT_EQ(f.simulated_ns, ns(r));
    EXPECT_GT(f.simulated_ns, 0.0);
    EXPECT_EQ(f.stats_flat["memory.bytes.total"], r.stats["memory"]["bytes"]["total"]);
    EXPECT_EQ(f.stats_flat["hiz.tiles_culled"], r.stats["hiz"]["tiles_culled"]);
    nlohmann::json m;
    mem.report(m);
    EXPECT_EQ(m["memory.bus_busy_ns"], r.stats["memory"]["bus_busy_ns"]);
    EXPECT_EQ(m["memory.reads"], r.stats["memory"]["reads"]);
}

INSTANTIATE_TEST_SUITE_P(
    Library, LibraryBuiltIn,
    ::testing::Values(Case{"default_lt", "", "", {}}, Case{"default_at", "", "", {"timing.mode=at"}},
                      Case{"ddr4_lt", "", "", {"memory.model=ddr4_2400"}},
                      Case{"ddr4_at", "", "", {"memory.model=ddr4_2400", "timing.mode=at"}},
                      Case{"do_pre_at", "", "paper1_do_pre", {"timing.mode=at"}},
                      Case{"chess_motion_lt", "chess_motion.json", "", {"scene.width=320", "scene.height=180"}}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

class LibraryMode : public ::testing::TestWithParam<const char*> {};

TEST_P(LibraryMode, OwnMemoryWithTwiceTheLatencyGivesALongerFrameAndTheSameHash) {
    const std::vector<std::string> sets = {std::string("timing.mode=") + GetParam()};
    const CliRun r = cli("", sets);
    ASSERT_EQ(r.rc, 0);
    const ResolvedConfig rc = resolve_config("", "", sets);
    const Scene scene = default_scene();
    DepthPipeline g1("g100", rc.cfg, options_for(scene)), g2("g200", rc.cfg, options_for(scene));
    FixedLatencyMemory m1("m100", g1.memory_end(), sc_time(100, SC_NS)), m2("m200", g2.memory_end(), sc_time(200, SC_NS));
    g1.memory.bind(m1.target);
    g2.memory.bind(m2.target);
    g1.render(scene);
    g2.render(scene);
    sc_core::sc_start();
    ASSERT_TRUE(g1.finished() && g2.finished());
    const FrameResult &f1 = g1.frames().at(0), &f2 = g2.frames().at(0);
    EXPECT_EQ(f1.hash, hash(r));
    EXPECT_EQ(f2.hash, hash(r));
    EXPECT_GT(f2.simulated_ns, f1.simulated_ns * 1.2) << "frame time follows the memory latency";
    // Every line transaction reached the user's memory (AT: as timing-only
    // four-phase transactions; the data came by debug transport).
    const uint64_t txns = f1.stats_flat["memory.transactions"].get<uint64_t>();
    EXPECT_EQ(m1.accesses, txns);
    EXPECT_EQ(m1.timing_only, std::string(GetParam()) == "at" ? txns : 0u);
}

TEST_P(LibraryMode, TwoPipelinesSharingABusGiveTheAloneFramesLonger) {
    const std::vector<std::string> sets = {std::string("timing.mode=") + GetParam()};
    const std::vector<std::string> sets_b = {sets[0], "scene.width=320", "scene.height=180"};
    const CliRun ra = cli("", sets), rb = cli(scene_path("chess_motion.json"), sets_b);
    ASSERT_EQ(ra.rc + rb.rc, 0);
    const ResolvedConfig rc = resolve_config("", "", sets);
    const Scene a = default_scene();
    Scene b = load_scene_file(scene_path("chess_motion.json"));
    b.width = 320;
    b.height = 180;
    DepthPipeline pa("a", rc.cfg, options_for(a));
    DepthPipeline pb("b", rc.cfg, options_for(b, pa.memory_end()));
    MemorySystem shared("shared", rc.cfg, pb.memory_end());
    pa.memory.bind(shared.target);
    pb.memory.bind(shared.target);
    pa.render(a);
    pb.render(b);
    sc_core::sc_start();
    ASSERT_TRUE(pa.finished() && pb.finished());
    const FrameResult &fa = pa.frames().at(0), &fb = pb.frames().at(0);
    EXPECT_EQ(fa.hash, hash(ra));
    EXPECT_EQ(fb.hash, hash(rb));
    EXPECT_GT(fa.simulated_ns, ns(ra));
    EXPECT_GT(fb.simulated_ns, ns(rb));
    // Each pipeline moved what it moves alone; the bus carried both.
    EXPECT_EQ(fa.stats_flat["memory.bytes.total"], ra.stats["memory"]["bytes"]["total"]);
    EXPECT_EQ(fb.stats_flat["memory.bytes.total"], rb.stats["memory"]["bytes"]["total"]);
    nlohmann::json m;
    shared.report(m);
    EXPECT_EQ(m["memory.reads"].get<uint64_t>() + m["memory.writes"].get<uint64_t>(),
              fa.stats_flat["memory.transactions"].get<uint64_t>() + fb.stats_flat["memory.transactions"].get<uint64_t>());
    EXPECT_GT(m["memory.bus_wait_ns"].get<double>(),
              ra.stats["memory"]["bus_wait_ns"].get<double>() + rb.stats["memory"]["bus_wait_ns"].get<double>());
}

// An animated scene: a glTF triangle sliding over a box and a sphere.
std::string write_animated_scene(const std::string& dir) {
    std::filesystem::create_directories(dir);
    const std::string p = dir + "/anim.json";
    std::ofstream(p) << R"({"name": "slide", "width": 160, "height": 96,
      "camera": {"position": [1.0, 0.5, 4.0], "target": [1.0, 0.5, 0.0], "yfov_deg": 50, "znear": 0.5, "zfar": 20},
      "objects": [
        {"type": "box", "size": [5.0, 3.0, 0.5], "transform": {"translate": [1.0, 0.5, -1.0]}},
        {"type": "sphere", "radius": 0.6, "transform": {"translate": [1.5, 0.4, 0.0]}},
        {"gltf": ")" << STOCHZ_SOURCE_DIR << R"(/testbench/data/anim/slide.gltf", "animation": "slide",
         "state": {"cull": "none"}}]})";
    return p;
}

TEST_P(LibraryMode, FrameSequenceGivesTheHashesOfSeparateRuns) {
    const std::vector<std::string> sets = {std::string("timing.mode=") + GetParam()};
    const std::string dir = temp_dir("anim");
    const std::string base = write_animated_scene(dir);
    const double times[] = {0.0, 0.3, 0.6, 0.9};
    std::vector<std::string> cli_hash, cli_tiles;
    for (double t : times) {  // each frame alone, through the CLI
        const std::string f = dir + "/frame_" + std::to_string(int(t * 10)) + ".json";
        nlohmann::json j = nlohmann::json::parse(slurp(base));
        j["shutter"] = {{"open", t}, {"close", t + 0.05}};
        std::ofstream(f) << j.dump();
        const CliRun r = cli(f, sets);
        ASSERT_EQ(r.rc, 0);
        cli_hash.push_back(hash(r));
        cli_tiles.push_back(r.stats["raster"]["tiles_hash"].get<std::string>());  // what left the rasterizer
    }
    EXPECT_GE(std::set<std::string>(cli_hash.begin(), cli_hash.end()).size(), 3u) << "the animation moves";
    const ResolvedConfig rc = resolve_config("", "", sets);
    const Scene first = load_scene_file_at(base, 0.0, 0.05);
    DepthPipeline gpu("gpu", rc.cfg, options_for(first));
    MemorySystem mem("mem", rc.cfg, gpu.memory_end());
    gpu.memory.bind(mem.target);
    for (double t : times) gpu.render(load_scene_file_at(base, t, t + 0.05));
    size_t seen = 0;
    gpu.on_frame = [&](const FrameResult& f) { EXPECT_EQ(f.index, seen++); };
    sc_core::sc_start();
    ASSERT_TRUE(gpu.finished());
    ASSERT_EQ(gpu.frames().size(), 4u);
    EXPECT_EQ(seen, 4u);
    for (size_t k = 0; k < 4; ++k) {
        const FrameResult& f = gpu.frames()[k];
        EXPECT_EQ(f.hash, cli_hash[k]) << "frame " << k;
        EXPECT_EQ(f.stats_flat["raster.tiles_hash"].get<std::string>(), cli_tiles[k]) << "frame " << k;
        EXPECT_GT(f.simulated_ns, 0.0);
        if (k) {
            EXPECT_EQ(f.start_ns, gpu.frames()[k - 1].end_ns) << "back to back";
        }
        EXPECT_EQ(f.stats_flat["frame.index"].get<size_t>(), k);
    }
    std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Library, LibraryMode, ::testing::Values("lt", "at"),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

// Counters over one frame: the same frame three times gives the same figures
// each time (caches start cold, HiZ feedback and the fast clear are per frame).
TEST(Library, TheSameFrameThriceHasTheSameFrameStats) {
    const ResolvedConfig rc = resolve_config("", "", {"hiz.algorithm=feedback"});
    const Scene scene = default_scene();
    DepthPipeline gpu("gpu", rc.cfg, options_for(scene));
    MemorySystem mem("mem", rc.cfg, gpu.memory_end());
    gpu.memory.bind(mem.target);
    for (int i = 0; i < 3; ++i) gpu.render(scene);
    sc_core::sc_start();
    ASSERT_EQ(gpu.frames().size(), 3u);
    const nlohmann::json& f0 = gpu.frames()[0].stats_flat;
    EXPECT_GT(f0["memory.bytes.total"].get<uint64_t>(), 0u);
    for (size_t k = 1; k < 3; ++k) {
        const nlohmann::json& fk = gpu.frames()[k].stats_flat;
        for (auto it = f0.begin(); it != f0.end(); ++it) {
            const std::string& key = it.key();
            if (key.rfind("frame.", 0) == 0 && key != "frame.simulated_ns" && key != "frame.tiles" &&
                key != "frame.tiles_never_written")
                continue;  // index, name, start, end, wall time
            if (key == "frontend.quantum_syncs") continue;  // syncs fall at multiples of the quantum
            ASSERT_TRUE(fk.contains(key)) << key;
            EXPECT_EQ(fk[key], it.value()) << "frame " << k << ": " << key;
        }
    }
}

// A front end of the user's own: replays triangles.bin records into triangles_in.
struct RecordPlayer : sc_core::sc_module {
    tlm_utils::simple_initiator_socket<RecordPlayer> out;
    std::vector<uint8_t> records;
    bool four_phase;
    tlm::tlm_response_status bad[3] = {};
    bool done = false;
    sc_core::sc_event resp_ev;
    RecordPlayer(sc_core::sc_module_name n, std::vector<uint8_t> r, bool nb)
        : sc_module(n), out("out"), records(std::move(r)), four_phase(nb) {
        out.register_nb_transport_bw(this, &RecordPlayer::bw);
        SC_HAS_PROCESS(RecordPlayer);
        SC_THREAD(run);
    }
    tlm::tlm_sync_enum bw(tlm::tlm_generic_payload&, tlm::tlm_phase& ph, sc_time&) {
        if (ph == tlm::BEGIN_RESP) resp_ev.notify();
        return tlm::TLM_COMPLETED;
    }
    void send(tlm::tlm_generic_payload& gp) {
        if (!four_phase) {
            sc_time d = sc_core::SC_ZERO_TIME;
            out->b_transport(gp, d);
            wait(d);  // no decoupling of our own
            return;
        }
        tlm::tlm_phase ph = tlm::BEGIN_REQ;
        sc_time d = sc_core::SC_ZERO_TIME;
        const tlm::tlm_sync_enum s = out->nb_transport_fw(gp, ph, d);
        if (s == tlm::TLM_ACCEPTED) wait(resp_ev);  // BEGIN_RESP: the rasterizer took the records
    }
    void write(uint64_t addr, uint8_t* p, uint32_t len, tlm::tlm_generic_payload& gp, tlm::tlm_command c = tlm::TLM_WRITE_COMMAND) {
        gp.set_command(c);
        gp.set_address(addr);
        gp.set_data_ptr(p);
        gp.set_data_length(len);
        gp.set_streaming_width(len);
        gp.set_byte_enable_ptr(nullptr);
        gp.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
        send(gp);
    }
    void run() {
        tlm::tlm_generic_payload gp;
        uint8_t junk[256] = {};
        write(DepthPipeline::kTrianglesAddress, junk, 128, gp, tlm::TLM_READ_COMMAND);
        bad[0] = gp.get_response_status();
        write(DepthPipeline::kTrianglesAddress, junk, 100, gp);
        bad[1] = gp.get_response_status();
        write(0x2000, junk, 128, gp);
        bad[2] = gp.get_response_status();
        const uint32_t batch = 8 * DepthPipeline::kTriangleRecordBytes;
        for (size_t off = 0; off < records.size(); off += batch) {
            write(DepthPipeline::kTrianglesAddress, records.data() + off,
                  uint32_t(std::min<size_t>(batch, records.size() - off)), gp);
            if (gp.get_response_status() != tlm::TLM_OK_RESPONSE) return;
        }
        uint32_t one = 1;
        write(DepthPipeline::kFrameEndAddress, reinterpret_cast<uint8_t*>(&one), 4, gp);
        done = gp.get_response_status() == tlm::TLM_OK_RESPONSE;
    }
};

TEST_P(LibraryMode, OwnFrontEndOnTrianglesInGivesTheCliHash) {
    const std::vector<std::string> sets = {std::string("timing.mode=") + GetParam()};
    const CliRun r = cli("", sets, " --dump triangles");
    ASSERT_EQ(r.rc, 0);
    const std::string bin = slurp(r.out + "/triangles.bin");
    std::filesystem::remove_all(r.out);
    ASSERT_GT(bin.size(), 0u);
    ASSERT_EQ(bin.size() % DepthPipeline::kTriangleRecordBytes, 0u);
    const ResolvedConfig rc = resolve_config("", "", sets);
    const Scene scene = default_scene();
    DepthPipeline gpu("gpu", rc.cfg, options_for(scene));
    MemorySystem mem("mem", rc.cfg, gpu.memory_end());
    gpu.memory.bind(mem.target);
    RecordPlayer fe("fe", std::vector<uint8_t>(bin.begin(), bin.end()), std::string(GetParam()) == "at");
    fe.out.bind(gpu.triangles_in);
    gpu.render(external_frame(scene, rc.cfg));
    sc_core::sc_start();
    EXPECT_EQ(fe.bad[0], tlm::TLM_COMMAND_ERROR_RESPONSE);
    EXPECT_EQ(fe.bad[1], tlm::TLM_BURST_ERROR_RESPONSE);
    EXPECT_EQ(fe.bad[2], tlm::TLM_ADDRESS_ERROR_RESPONSE);
    ASSERT_TRUE(fe.done);
    ASSERT_TRUE(gpu.finished());
    const FrameResult& f = gpu.frames().at(0);
    EXPECT_EQ(f.hash, hash(r));
    EXPECT_EQ(f.stats_flat["frontend.triangles_sent"], r.stats["frontend"]["triangles_sent"]);
    EXPECT_EQ(f.stats_flat["memory.bytes.total"], r.stats["memory"]["bytes"]["total"]);
}

TEST(Library, BadOptionsAreInputErrors) {
    const ResolvedConfig rc = resolve_config();
    PipelineOptions o;
    EXPECT_THROW(DepthPipeline("zero", rc.cfg, o), InputError);
    o.width = 64;
    o.height = 64;
    o.memory_base = 100;
    EXPECT_THROW(DepthPipeline("unaligned", rc.cfg, o), InputError);
    EXPECT_THROW(resolve_config("no_such_preset"), InputError);
    EXPECT_THROW(resolve_config("", "", {"hiz.algorithm=sideways"}), InputError);
}

TEST(Library, ASceneOfAnotherSizeIsAnInputError) {
    const ResolvedConfig rc = resolve_config();
    Scene s = default_scene();
    DepthPipeline gpu("gpu", rc.cfg, options_for(s));
    s.width += 8;
    EXPECT_THROW(gpu.render(s), InputError);
}

TEST(Library, AMemoryTooSmallForTheFootprintIsAClearError) {
    const ResolvedConfig rc = resolve_config();
    const Scene scene = default_scene();
    DepthPipeline gpu("gpu", rc.cfg, options_for(scene));
    FixedLatencyMemory small("small", gpu.memory_bytes() / 2, sc_time(10, SC_NS));
    gpu.memory.bind(small.target);
    gpu.render(scene);
    sc_core::sc_report_handler::set_actions(sc_core::SC_ERROR, sc_core::SC_THROW);
    try {
        sc_core::sc_start();
        FAIL() << "no error";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("footprint"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(gpu.finished());
}

}  // namespace
