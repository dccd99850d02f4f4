#include "tlm/system.h"

#include <sys/resource.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <sstream>

#include "rtl_models/frontend_core.h"
#include "tlm/activity.h"
#include "tlm/capture.h"
#include "tlm/memory_system.h"
#include "tlm/pipeline.h"
#include "tlm/record.h"
#include "tlm/trace.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;

DepthGlobals frame_depth_globals(const Scene& scene, const Config& cfg) {
    DepthGlobals g = scene_depth_globals(scene, cfg.depth.format);
    const std::string& o = cfg.raster.descriptor_origin;
    g.origin = o == "screen" ? DescriptorOrigin::Screen : o == "grid8" ? DescriptorOrigin::Grid8 : DescriptorOrigin::Local;
    return g;
}

TileGeometry make_tile_geometry(const Config& cfg, int width, int height) {
    TileGeometry geo;
    geo.width = width;
    geo.height = height;
    geo.tile_w = int(cfg.raster.tile_width);
    geo.tile_h = int(cfg.raster.tile_height);
    geo.spp = int(cfg.scene.spp);
    geo.tile_samples = int(cfg.raster.tile_samples);
    geo.split = cfg.raster.tile_split == "lens" ? TileSplit::Lens : TileSplit::Time;
    geo.init_groups(SamplePattern(geo.spp, cfg.scene.seed));
    return geo;
}

Scene resolve_scene_size(Scene s, const Config& cfg) {
    if (cfg.scene.width) s.width = int(cfg.scene.width);
    if (cfg.scene.height) s.height = int(cfg.scene.height);
    return s;
}

nlohmann::json nest_dotted(const nlohmann::json& flat) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = flat.begin(); it != flat.end(); ++it) {
        nlohmann::json* j = &out;
        const std::string& k = it.key();
        size_t s = 0;
        while (true) {
            size_t d = k.find('.', s);
            if (d == std::string::npos) { (*j)[k.substr(s)] = it.value(); break; }
            j = &(*j)[k.substr(s, d - s)];
            s = d + 1;
        }
    }
    return out;
}

// Coarse-buffer bytes a depth tile (the HiZ unit owns the layout of each algorithm).
uint64_t hiz_bytes_per_tile(const Config& cfg, const TileGeometry&) { return HizUnit::coarse_bytes_per_tile(cfg); }

// The depth cache of a placement: post-cache allocates whole uncompressed tiles.
CacheConfig depth_cache_config(const Config& cfg, const TileGeometry& g) {
    CacheConfig c = cfg.cache.depth;
    if (cfg.codec.compressing() && cfg.codec.placement == "post") c.line_bytes = uint32_t(g.tile_bytes());
    return c;
}

FrameResult run_frame(const Scene& scene, const Config& cfg, const nlohmann::json& resolved, const RunOptions& opt) {
    auto wall0 = std::chrono::steady_clock::now();
    std::unique_ptr<TraceRecorder> trace;
    if (opt.trace_max_events && cfg.timed()) trace = std::make_unique<TraceRecorder>(opt.trace_max_events);
    TraceRecorder::set_active(trace.get());
    std::unique_ptr<Activity> activity;
    if (cfg.timed()) activity = std::make_unique<Activity>(sc_time(cfg.timing.series_bin_ns, SC_NS), opt.vcd_max_events);
    Activity::set_active(activity.get());
    StallNote::set(nullptr);
    StallNote::progress().store(0);

    std::unique_ptr<Capture> capture;
    if (!opt.capture_dir.empty())
        capture = std::make_unique<Capture>(opt.capture_dir, opt.capture_links, cfg, resolved, scene,
                                            make_tile_geometry(cfg, scene.width, scene.height),
                                            frame_depth_globals(scene, cfg));

    // The platform: one pipeline ("stochz": its blocks are stochz.rasterizer,
    // stochz.hiz, ...) on the built-in bus and memory. The memory system
    // first, so a capture has seen every link when the pipeline starts it.
    PipelineOptions po;
    po.width = scene.width;
    po.height = scene.height;
    po.keep_triangles = opt.keep_triangles;
    po.record_decisions = opt.record_decisions;
    po.progress = opt.progress;
    po.capture = capture.get();
    std::shared_ptr<FrameRecorder> record;  // --record (tlm/record.h)
    if (!opt.record_path.empty()) {
        // The CLI allows --record with LT only (a functional run has no time, AT times its accesses later).
        if (!cfg.lt()) throw std::logic_error("the event log is recorded in timing.mode=lt only");
        const TileGeometry geo = make_tile_geometry(cfg, scene.width, scene.height);
        record = std::make_shared<FrameRecorder>(opt.record_path, MemoryMap(geo, HizUnit::coarse_bytes_per_tile(cfg)),
                                                 uint32_t(geo.samples_per_tile()));
        po.record = record.get();
    }
    auto mem = std::make_unique<MemorySystem>("memory_system", cfg,
                                              DepthPipeline::footprint(cfg, scene.width, scene.height), capture.get());
    auto pipe = std::make_unique<DepthPipeline>("stochz", cfg, po);
    pipe->memory.bind(mem->target);
    pipe->render(scene);
    FrameRecorder::set_active(record.get());
    {
        WallWatchdog wall(cfg.timing.watchdog_ms, [] { return std::string("the frame is still running"); });
        sc_start();
    }
    TraceRecorder::set_active(nullptr);
    Activity::set_active(nullptr);
    FrameRecorder::set_active(nullptr);
    if (pipe->stalled() || !pipe->finished()) {
        std::string m = pipe->stalled() ? pipe->stall_message()
                                        : std::string("stall: the kernel ran out of events at ") +
                                              std::to_string(sc_time_stamp().to_seconds() * 1e9) +
                                              " ns with the frame unfinished; blocked: " +
                                              (StallNote::get() ? StallNote::get() : "unknown");
        (void)pipe.release();  // its front-end thread is still suspended inside a block: never destroy it
        (void)mem.release();
        throw StallError(m);
    }
    if (capture) capture->close();
    FrameResult r = std::move(pipe->frames().front());
    if (trace) r.trace_json = trace->json();
    if (activity && opt.vcd_max_events) r.vcd = activity->vcd();
    if (record) {
        // What the event log needs to be read on its own (docs/RECORD.md, "frame").
        nlohmann::json meta = pipe->record_layout();
        meta["scene"] = scene.name;
        meta["hash"] = r.hash;
        meta["config"] = resolved;
        record->final_state(r.tile_modes, r.tile_stored_bytes, r.coarse);
        record->write_footer(meta);
        r.record = record;
    }

    nlohmann::json flat;
    mem->report(flat);  // the bus and memory (the bus's totals equal the pipeline's own traffic here)
    for (auto it = r.stats_flat.begin(); it != r.stats_flat.end(); ++it) flat[it.key()] = it.value();
    if (capture) {
        flat["capture.links"] = capture->recorded_links();
        flat["capture.records"] = capture->records();
        flat["capture.bytes"] = capture->bytes();
    }
    if (activity) activity->report(flat);
    flat["frame.wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) == 0) flat["frame.peak_rss_kb"] = uint64_t(ru.ru_maxrss);  // Linux: kB
    r.stats_flat = flat;
    r.stats = nest_dotted(flat);
    r.stats["config"] = resolved;
    return r;
}

}  // namespace stochz
