// The system top: instantiates and binds every block (the module graph of
// docs/ARCHITECTURE.md), runs one frame and reads the final depth buffer back
// from the memory model through the tile table and the codec.
//
//   GeometryFrontEnd -> Rasterizer -> HizUnit -> DepthUnit
//                                       |   ^         |   |
//                                       |   '-feedback'   |
//                                  HiZ cache     depth cache, tile-table cache
//                                       |           |            |
//                                       |       CodecUnit        |
//                                       '----> MemoryBus <-------'
//                                                  |
//                                                Memory
// SystemC elaborates once a process: call run_frame at most once. A frame
// that stops making progress throws StallError (tlm/watchdog.h).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rtl_models/scene.h"
#include "rtl_models/triangle.h"
#include "tlm/config.h"
#include "tlm/hiz_unit.h"
#include "tlm/memory_map.h"

namespace stochz {

class Memory;

struct RunOptions {
    // --capture: record these links ("all": every one) into capture_dir (tlm/capture.h).
    std::vector<std::string> capture_links;
    std::string capture_dir;
    bool keep_triangles = false;
    bool record_decisions = false;
    bool progress = false;
    size_t trace_max_events = 0;  // > 0: record the transaction timeline (--trace perfetto)
    size_t vcd_max_events = 0;    // > 0: record signal changes for trace.vcd (--trace vcd)
};

struct FrameResult {
    int width = 0, height = 0, spp = 0;
    std::vector<uint32_t> depth;   // depth.bin order: row-major pixels, then sample index
    std::vector<ClipTriangle> triangles;
    std::vector<CoarseDecisionRecord> decisions;
    std::vector<uint32_t> hiz_culls_per_tile;   // per screen tile, summed over sample groups
    std::vector<CoarseEntry> coarse;            // final coarse buffer, by tile index
    TileGeometry tile_geometry;
    // Per tile at the end of the frame (tile index order): codec mode (0xff =
    // clear) and bytes stored in memory; mode_names[m] for modes 0-15.
    std::vector<uint8_t> tile_modes;
    std::vector<uint32_t> tile_stored_bytes;
    std::vector<std::string> mode_names;
    nlohmann::json stats;                       // nested, every stats.json key
    std::string hash;
    std::string trace_json;                     // with RunOptions::trace_max_events
    std::string vcd;                            // with RunOptions::vcd_max_events
};

// The tile layout of a frame: size, tiles, sample groups (with the pattern's strata).
TileGeometry make_tile_geometry(const Config& cfg, int width, int height);

// The depth-function constants of a frame (camera, lens, format, descriptor origin).
DepthGlobals frame_depth_globals(const Scene& scene, const Config& cfg);

// The blocks as the system top builds them (also the replay harness, tlm/replay.h):
// the memory model of memory.model, the depth cache of the codec placement
// (post-cache: a line is a whole tile), the coarse-buffer bytes of a tile.
std::unique_ptr<Memory> make_memory(const Config& cfg, const MemoryMap& map);
CacheConfig depth_cache_config(const Config& cfg, const TileGeometry& g);
uint64_t hiz_bytes_per_tile(const Config& cfg, const TileGeometry& g);

// Applies scene.width/height overrides from the config.
Scene resolve_scene_size(Scene s, const Config& cfg);

FrameResult run_frame(const Scene& scene, const Config& cfg, const nlohmann::json& resolved_config,
                      const RunOptions& opt);

// "a.b.c": v  ->  {"a": {"b": {"c": v}}}
nlohmann::json nest_dotted(const nlohmann::json& flat);

}  // namespace stochz
