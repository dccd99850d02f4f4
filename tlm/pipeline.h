// The depth pipeline as a module for your own virtual platform
// (docs/LIBRARY.md): front end, rasterizer, HiZ unit, fragment shader, depth
// unit, codec and the depth, HiZ and tile-table caches, with one TLM-2.0
// initiator socket to the memory side and an optional input socket for a
// front end of your own.
//
//   memory        tlm_initiator_socket (generic payload, base protocol):
//                 blocking b_transport with data in functional and LT; in AT
//                 debug transport for the data (functional first) and the
//                 four phases for the timing (tlm/memory_port.h). Bind it to
//                 your interconnect or memory, or to a MemorySystem. The
//                 pipeline's buffers occupy [memory_base, memory_end).
//   triangles_in  optional target socket for your own front end: writes of
//                 128-byte triangle records (CONTRACT.md's triangles.bin
//                 layout) at kTrianglesAddress, and a write at
//                 kFrameEndAddress to end the frame (it completes when the
//                 frame is done); b_transport, or the four phases (BEGIN_RESP
//                 when the rasterizer's FIFO took the records)
//
// Frames: render() queues a frame; they run back to back in one sc_start,
// each on a fast-cleared buffer with empty caches, each read back through
// the memory port's debug transport when it ends. frames() holds every
// finished frame's result with its own stats (the counters over that frame).
// SystemC elaborates once a process: build every pipeline before sc_start.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/depth_function.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/render_state.h"
#include "rtl_models/scene.h"
#include "rtl_models/triangle.h"
#include "tlm/config.h"
#include "tlm/hiz_unit.h"

namespace stochz {

class Capture;

// What a pipeline is built for: its render target and where its buffers sit.
class FrameRecorder;

struct PipelineOptions {
    int width = 0, height = 0;     // render target in pixels (spp, format, tiles: the Config); every frame matches it
    uint64_t memory_base = 0;      // first byte of the pipeline's buffers behind `memory`; a multiple of 4096
    bool keep_depth = true;        // FrameResult::depth of every frame (the hash is computed either way)
    bool keep_triangles = false;   // FrameResult::triangles (what the front end sent)
    bool record_decisions = false; // FrameResult::decisions (every HiZ decision)
    bool progress = false;         // progress of long frames on stderr
    Capture* capture = nullptr;    // the CLI's --capture (tlm/capture.h; LT, one frame): links through its taps
    FrameRecorder* record = nullptr;  // the CLI's --record (tlm/record.h; LT, one frame): the event log
};

// One frame of a sequence: what to draw. (The unit a multi-pass frame will
// reuse as a pass; docs/LIBRARY.md, "Frames".)
struct FrameRequest {
    std::string name;
    // Drawn by the built-in front end. Null: the triangles come on
    // triangles_in, and `globals` and `shaders` describe the frame.
    std::shared_ptr<const Scene> scene;
    DepthGlobals globals;               // camera and lens constants (frame_depth_globals)
    std::vector<ShaderState> shaders;   // per draw index of the records (missing ones: plain early Z)
};

// A frame for triangles_in whose camera, lens and per-draw state are those of `scene`.
FrameRequest external_frame(const Scene& scene, const Config& cfg, const std::string& name = "");

struct FrameResult {
    size_t index = 0;                 // position in the pipeline's sequence
    std::string name;
    double start_ns = 0, end_ns = 0;  // simulated time the frame began and ended
    double simulated_ns = 0;          // end - start (0 in functional mode)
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
    nlohmann::json stats;                       // nested, stats.json keys (the pipeline's, over this frame)
    nlohmann::json stats_flat;                  // the same with dotted keys
    std::string hash;                           // depth_buffer.hash
    std::string trace_json;                     // run_frame with RunOptions::trace_max_events
    std::string vcd;                            // run_frame with RunOptions::vcd_max_events
    std::shared_ptr<FrameRecorder> record;      // run_frame with RunOptions::record_path: the finished log
};

class DepthPipeline : public sc_core::sc_module {
public:
    tlm::tlm_initiator_socket<32> memory;
    tlm_utils::simple_target_socket_optional<DepthPipeline> triangles_in;

    // triangles_in's addresses (docs/LIBRARY.md, "Your own front end").
    static constexpr uint64_t kTrianglesAddress = 0x0;
    static constexpr uint64_t kFrameEndAddress = 0x1000;
    static constexpr uint32_t kTriangleRecordBytes = kTriangleRecordWords * 4;

    // cfg: a parsed configuration (resolve_config / parse_config). Bad
    // options (size, base) throw InputError.
    DepthPipeline(sc_core::sc_module_name name, const Config& cfg, const PipelineOptions& opt);
    ~DepthPipeline() override;

    uint64_t memory_base() const;
    uint64_t memory_bytes() const;  // the footprint: depth tiles, HiZ coarse entries, tile table
    uint64_t memory_end() const { return memory_base() + memory_bytes(); }  // a multiple of 4096
    // memory_bytes() of a pipeline built for cfg at width x height (to size a memory first).
    static uint64_t footprint(const Config& cfg, int width, int height);
    const TileGeometry& tile_geometry() const;

    // Queue a frame (before sc_start, or from on_frame). The scene must have
    // the pipeline's width and height (resolve_scene_size); InputError if not.
    void render(const Scene& scene, const std::string& name = "");
    void render(FrameRequest frame);
    // Called in simulation as each frame finishes (its result is in frames()).
    std::function<void(const FrameResult&)> on_frame;
    const std::vector<FrameResult>& frames() const;
    std::vector<FrameResult>& frames();
    // Every queued frame finished.
    bool finished() const;
    // The watchdog stopped the simulation (docs/TIMING.md, "Stall watchdog").
    bool stalled() const;
    std::string stall_message() const;
    // Cumulative counters of every block since elaboration, dotted keys.
    void report(nlohmann::json& flat) const;
    // The layout an event log (--record) is read with: tiles, memory map,
    // caches, codec, the last frame's end (docs/RECORD.md, "frame").
    nlohmann::json record_layout() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    void input_b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& delay);
};

}  // namespace stochz
