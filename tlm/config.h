// The architecture configuration: typed structs parsed from JSON (defaults,
// then a preset, then --config, then --set key.path=value). Every field has
// a default and a range check; unknown keys are errors. The resolved JSON is
// written to stats.json under "config".
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rtl_models/codec.h"
#include "rtl_models/depth_format.h"

namespace stochz {

struct CacheConfig {
    uint32_t size_kb = 32;
    uint32_t ways = 4;        // 0: fully associative
    uint32_t hit_cycles = 2;
    uint32_t line_bytes = 64; // 64, 128 or 256; clients access 64-byte sectors
    std::string set_index = "modulo";  // modulo | xor (hashed set index; rtl_models/cache_model.h)
};

struct Config {
    struct Hiz {
        std::string algorithm = "forward";  // none | oracle | forward | instant_feedback | feedback | zmask | packed_zmask | tzslice
        uint32_t latency_cycles = 4;
        uint32_t zmask_layers = 2;          // ZMASK zmax layers (2-4)
        uint32_t zmask_samples = 32;        // samples a ZMASK tile (Paper IV: 32); a depth tile holds several
        double feedback_latency_ns = 100.0; // feedback: extra delay of a zmax message on its way to HiZ
        uint64_t feedback_delay_tiles = 0;  // feedback: then waits until this many more tiles passed HiZ (Paper IV Fig. 7 FIFO)
        std::string feedback_trigger = "update";  // feedback: a message per tile update | per depth-cache eviction of the tile
        std::string core = "cpp";  // ZMASK test and update: cpp (rtl_models/hiz_zmask) | rtl (Verilated rtl/zmask_hiz.sv, tlm/hiz_zmask_rtl.h)
    } hiz;
    struct Codec {
        std::string name = "raw";          // raw | depth_offset | plane | combined | anchor | aham11 | aham11_do | gpe
        std::string placement = "post";    // pre | post | hybrid (Paper I; tlm/codec_unit.h)
        std::string do_update = "brute";   // codec.depth_offset.update: brute | opportunistic (Paper I §3.2)
        uint32_t do_ref_bits = 16;         // codec.depth_offset.ref_bits: 16 (Paper I) | 32
        uint32_t do_max_percent = 100;  // codec.depth_offset.max_percent: largest DO mode, % of raw lines
        uint32_t pe_max_planes = 4;        // codec.plane.max_planes
        // Latency (cycles from start to result) and throughput (cycles between
        // tile starts) of the compressor and the decompressor.
        uint32_t compress_cycles = 4, compress_interval_cycles = 1;
        uint32_t decompress_cycles = 2, decompress_interval_cycles = 1;
        CodecOptions options() const {
            CodecOptions o;
            o.name = name;
            o.do_opportunistic = do_update == "opportunistic" || placement == "hybrid";
            o.do_ref_bits = do_ref_bits;
            o.do_max_percent = do_max_percent;
            o.pe_max_planes = pe_max_planes;
            return o;
        }
        bool compressing() const { return name != "raw"; }
    } codec;
    struct Caches {
        CacheConfig depth{32, 4, 2, 64, "modulo"}, hiz{16, 4, 1, 64, "modulo"}, tile_table{4, 4, 1, 64, "modulo"};
    } cache;
    struct Memory {
        double latency_ns = 100.0;
        uint32_t bytes_per_cycle = 32;
        double clock_mhz = 1000.0;
        uint32_t transaction_bytes = 64;
        std::string model = "fixed";  // fixed (latency_ns) | ddr4_2400 | lpddr4_3200 | gddr6_16g | hbm2 | hbm2_14_14_14
        uint32_t channels = 1;         // DRAM channels (address-interleaved)
        std::string page_policy = "open";  // open | closed
        // AT bus: 0 = each client queues its own requests and the bus
        // arbitrates between them (END_REQ at the grant); N = one shared FIFO
        // of N requests at the bus (END_REQ on entry), as LT's calendar is.
        uint32_t bus_queue_depth = 0;
    } memory;
    struct Timing {
        std::string mode = "lt";  // functional | lt | at (docs/TIMING.md)
        double quantum_ns = 1000.0;   // LT only; see quantum_rule() for the feedback bound
        double clock_mhz = 1000.0;  // pipeline clock
        bool allow_large_quantum = false;  // let quantum_ns exceed the shortest feedback loop
        double watchdog_ms = 14400000.0;   // wall-clock bound of a frame, 4 h (0: off)
        double watchdog_sim_ns = 1e10;     // simulated-time bound of a frame (0: off)
        double stall_ns = 1e6;             // no block progresses this long (simulated): a stall
        double series_bin_ns = 1000.0;     // bin of the series.queue.* occupancy series
        std::string debug_stall = "none";  // test hook: none | rasterizer | bus | rasterizer_spin
        bool bus_order_check = false;      // memory.bus_order.*: replay the bus's arrivals in time order
    } timing;
    struct Raster {
        uint32_t tile_width = 8, tile_height = 8;
        uint32_t tile_samples = 0;         // n samples a pixel in a tile; 0 = spp
        std::string tile_split = "time";   // how n < spp splits a pixel's samples: time | lens
        uint32_t defocus_coefficients = 8; // 8 (Paper III Eq. 32) or 6 (its addendum, corrected)
        // local (expanded per 8x8 block in x, y, t, u, v) | screen (Paper III) | grid8 (re-based in x, y only)
        std::string descriptor_origin = "local";
        std::string traversal = "hull";    // 5D sample traversal: hull (time-bin bounds, fp32 test) | brute (the reference)
        uint32_t sample_table_mb = 64;     // hull: byte budget of the per-tile (t, u, v) tables
        uint32_t samples_per_cycle = 16;
        uint32_t setup_cycles = 2;
        uint32_t fifo_depth = 8;
    } raster;
    struct FrontEnd {
        uint32_t cycles_per_triangle = 1;
    } frontend;
    struct ZTest {
        uint32_t samples_per_cycle = 16;
        uint32_t fifo_depth = 8;
        uint32_t tiles_in_flight = 8;
    } ztest;
    struct Shader {  // fragment shader block (tlm/fragment_shader.h)
        uint32_t samples_per_cycle = 32;  // lanes: sample-shading cycles retired per clock
        uint32_t fifo_depth = 8;
    } shader;
    struct Depth {
        DepthFormat format = DepthFormat::Unorm24;
    } depth;
    struct SceneCfg {
        uint32_t spp = 4;
        uint64_t seed = 1;
        uint32_t width = 0, height = 0;  // 0: the scene's own size
    } scene;

    bool timed() const { return timing.mode != "functional"; }  // simulated time exists (lt, at)
    // The blocks compute their own times (LT). In AT they run their functional
    // cores and the AT blocks time what they recorded (tlm/at_job.h).
    bool lt() const { return timing.mode == "lt"; }
    bool at() const { return timing.mode == "at"; }
    uint32_t tile_samples() const { return raster.tile_samples ? raster.tile_samples : scene.spp; }
};

// The shortest latency that closes a loop through simulated time (ns), or 0
// when nothing does: the HiZ feedback path (hiz.algorithm=feedback) takes
// hiz.feedback_latency_ns plus the HiZ test and one depth-unit cycle of the
// tile that caused the message. Back-pressure between blocks is returned in
// the call chain, so it puts no bound on the quantum.
double shortest_loop_latency_ns(const Config& c);

// The quantum rule (LT): quantum_ns <= shortest_loop_latency_ns unless
// timing.allow_large_quantum; an InputError naming timing.quantum_ns otherwise.
void check_quantum_rule(const Config& c, const std::string& file);

// Defaults as JSON (the schema: every valid key with its type).
nlohmann::json default_config_json();

// Recursively merges `patch` into `base`; a key not in base, or a value of
// another type, is an InputError naming `file` and the dotted path.
void merge_config(nlohmann::json& base, const nlohmann::json& patch, const std::string& file,
                  const std::string& path = "");

// Applies one "key.path=value" override (value parsed as JSON, else taken as a string).
void apply_set(nlohmann::json& cfg, const std::string& assignment);

// Typed config with range checks; InputError names `file` and the field.
Config parse_config(const nlohmann::json& cfg, const std::string& file);

// Reads a --config file (InputError on missing file or malformed JSON).
nlohmann::json read_json_file(const std::string& path);

struct Preset {
    std::string name, summary;
    nlohmann::json patch;
};
const std::vector<Preset>& presets();
const Preset* find_preset(const std::string& name);

// The CLI's layering in one call (docs/LIBRARY.md): defaults, then `preset`,
// then the JSON `file`, then each "key.path=value" of `sets`; the quantum
// rule applied (a quantum nobody chose is lowered to the shortest feedback
// loop; docs/TIMING.md). Empty preset / file: none. InputError on bad input.
struct ResolvedConfig {
    Config cfg;
    nlohmann::json json;  // the resolved tree (stats.json "config")
};
ResolvedConfig resolve_config(const std::string& preset = "", const std::string& file = "",
                              const std::vector<std::string>& sets = {});

}  // namespace stochz
