// One frame the way the CLI runs it: a DepthPipeline (tlm/pipeline.h: every
// block of the module graph in docs/ARCHITECTURE.md, bound in one place)
// bound to the built-in MemorySystem (tlm/memory_system.h), through the same
// public API a user's sc_main uses (docs/LIBRARY.md). The final depth buffer
// is read back from the memory model through the tile table and the codec.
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
#include "tlm/pipeline.h"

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
    std::string record_path;      // not empty: the event log is written there (--record; tlm/record.h)
};

// FrameResult: tlm/pipeline.h.

// The tile layout of a frame: size, tiles, sample groups (with the pattern's strata).
TileGeometry make_tile_geometry(const Config& cfg, int width, int height);

// The depth-function constants of a frame (camera, lens, format, descriptor origin).
DepthGlobals frame_depth_globals(const Scene& scene, const Config& cfg);

// The blocks as the pipeline and the memory system build them (also the replay harness, tlm/replay.h):
// the memory model of memory.model, the depth cache of the codec placement
// (post-cache: a line is a whole tile), the coarse-buffer bytes of a tile.
std::unique_ptr<Memory> make_memory(const Config& cfg, const MemoryMap& map);
CacheConfig depth_cache_config(const Config& cfg, const TileGeometry& g);
uint64_t hiz_bytes_per_tile(const Config& cfg, const TileGeometry& g);

// Applies scene.width/height overrides from the config.
Scene resolve_scene_size(Scene s, const Config& cfg);

// stats: the pipeline's frame stats, the memory system's and the run's
// (series.queue.*, frame.peak_rss_kb), with `resolved_config` as "config".
FrameResult run_frame(const Scene& scene, const Config& cfg, const nlohmann::json& resolved_config,
                      const RunOptions& opt);

// "a.b.c": v  ->  {"a": {"b": {"c": v}}}
nlohmann::json nest_dotted(const nlohmann::json& flat);

}  // namespace stochz
