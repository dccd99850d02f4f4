#include "tlm/system.h"

#include <sys/resource.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <sstream>

#include "rtl_models/frontend_core.h"
#include "rtl_models/hash.h"
#include "rtl_models/hiz_zmask.h"
#include "rtl_models/tile_table.h"
#include "tlm/at_bus.h"
#include "tlm/at_cache.h"
#include "tlm/at_pipeline.h"
#include "tlm/cache_block.h"
#include "tlm/capture.h"
#include "tlm/codec_unit.h"
#include "tlm/depth_unit.h"
#include "tlm/fragment_shader.h"
#include "tlm/frontend.h"
#include "tlm/hiz_zmask_rtl.h"
#include "tlm/line_access.h"
#include "tlm/memory.h"
#include "tlm/rasterizer.h"
#include "tlm/activity.h"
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

std::unique_ptr<Memory> make_memory(const Config& cfg, const MemoryMap& map) {
    if (cfg.memory.model == "fixed")
        return std::make_unique<Memory>("memory", map.end, sc_time(cfg.memory.latency_ns, SC_NS));
    DramTiming t = cfg.memory.model == "ddr4_2400"     ? DramTiming::DDR4_2400()
                   : cfg.memory.model == "lpddr4_3200" ? DramTiming::LPDDR4_3200()
                   : cfg.memory.model == "gddr6_16g"   ? DramTiming::GDDR6_16G()
                   : cfg.memory.model == "hbm2"        ? DramTiming::HBM2()
                                                       : DramTiming::HBM2_14_14_14();
    DramConfig d = DramConfig::from(t, cfg.memory.channels);
    d.request_bytes = cfg.memory.transaction_bytes;
    d.policy = cfg.memory.page_policy == "closed" ? DramPagePolicy::Closed : DramPagePolicy::Open;
    return std::make_unique<Memory>("memory", map.end, d, cfg.lt());
}

namespace {

// Top module: owns every block and the bindings (through the capture taps
// when links are captured, tlm/capture.h).

struct Top : sc_module {
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    std::unique_ptr<Memory> memory_ptr;
    Memory& memory;
    MemoryBus bus;
    CodecUnit codec;
    CacheBlock depth_cache, hiz_cache, tile_table_cache;
    DepthUnit depth_unit;
    std::vector<ShaderState> shaders;  // fragment shader: per-draw state (Fig. 13 path)
    FragmentShader shader;
    HizUnit hiz;
    Rasterizer raster;
    GeometryFrontEnd frontend;
    Watchdog watchdog;
    std::vector<DepthUnit::TileTiming> tile_log;  // drained after every triangle into the activity series
    int act_tiles_ = -1;
    // timing.mode=at (tlm/at_job.h): the recorder, and the AT blocks that time what it records.
    bool at_mode = false;
    std::unique_ptr<AtRecorder> at_rec;
    AtUnits at_units;
    std::unique_ptr<AtMemoryBus> at_bus;
    std::unique_ptr<AtCache> at_cache[kAtCaches];
    std::unique_ptr<AtHizStage> at_hiz;
    std::unique_ptr<AtDepthStage> at_depth;
    AtJob flush_job;
    Capture* capture;  // --capture: links are bound through its taps (null: bound directly)
    std::unique_ptr<ZMaskCore> zmask_rtl;  // hiz.core=rtl: the Verilated ZMASK core (tlm/hiz_zmask_rtl.h)

    Top(sc_module_name n, const Scene& scene, const Config& cfg, const TileGeometry& g, Capture* cap = nullptr)
        : sc_module(n), geo(g), map(g, hiz_bytes_per_tile(cfg, g)), pattern(int(cfg.scene.spp), cfg.scene.seed),
          globals(frame_depth_globals(scene, cfg)),
          memory_ptr(make_memory(cfg, map)), memory(*memory_ptr),
          bus("bus", map, cfg.memory.transaction_bytes, cfg.memory.bytes_per_cycle, cfg.memory.clock_mhz,
              cfg.lt()),
          codec("codec", cfg, map, pattern, geo, &globals),
          depth_cache("depth_cache", depth_cache_config(cfg, g), cfg.timing.clock_mhz, cfg.lt(),
                      cfg.memory.transaction_bytes),
          hiz_cache("hiz_cache", HizUnit::cache_config(cfg), cfg.timing.clock_mhz, cfg.lt(), cfg.memory.transaction_bytes),
          tile_table_cache("tile_table_cache", cfg.cache.tile_table, cfg.timing.clock_mhz, cfg.lt(),
                           cfg.memory.transaction_bytes),
          depth_unit("depth_unit", cfg, map, pattern, geo), shaders(scene.shader_states()),
          shader("fragment_shader", cfg, pattern, geo, &shaders), hiz("hiz", cfg, map),
          raster("rasterizer", cfg, pattern, geo, globals), frontend("frontend", scene, cfg),
          watchdog("watchdog",
                   // A stall is no progress for longer than any quantum sync can hide it.
                   max_t(sc_time(cfg.timing.stall_ns, SC_NS), 2 * sc_time(cfg.timing.quantum_ns, SC_NS)),
                   sc_time(cfg.timing.watchdog_sim_ns, SC_NS),
                   [this] { return frontend.sent() + bus.transactions() + memory.reads() + memory.writes(); },
                   [this] { return frontend.committed(); },
                   [this, total = scene.triangle_count()] {
                       std::ostringstream o;
                       o << "frontend sent " << frontend.sent() << " triangles (scene: " << total
                         << " source triangles), bus moved " << bus.transactions() << " transactions";
                       return o.str();
                   }),
          capture(cap) {
        bind_pipe(cap, "frontend-rasterizer", frontend.triangles_out, raster.triangles_in);
        bind_pipe(cap, "rasterizer-hiz", raster.tiles_out, hiz.tiles_in);
        bind_pipe(cap, "hiz-fragment_shader", hiz.tiles_out, shader.tiles_in);  // fragment shader between HiZ and the depth unit
        bind_pipe(cap, "fragment_shader-depth_unit", shader.tiles_out, depth_unit.tiles_in);
        hiz.set_shader_states(&shaders);
        if (cfg.hiz.core == "rtl") zmask_rtl = attach_rtl_zmask_core(hiz, cfg);
        bind_pipe(cap, "depth_unit-hiz", depth_unit.feedback_out, hiz.feedback_in);
        bind_line(cap, "hiz-hiz_cache", hiz.to_cache, hiz_cache.target);
        bind_line(cap, "depth_unit-depth_cache", depth_unit.to_depth_cache, depth_cache.target);
        bind_line(cap, "depth_unit-tile_table_cache", depth_unit.to_tile_table, tile_table_cache.target);
        if (cfg.hiz.feedback_trigger == "eviction")
            depth_cache.set_evict_listener([this](uint64_t addr, uint32_t bytes, const sc_time& at) {
                if (capture) return capture->evict(addr, bytes, at, [&] { depth_unit.on_depth_evict(addr, bytes, at); });
                depth_unit.on_depth_evict(addr, bytes, at);
            });
        // The codec's placement (tlm/codec_unit.h): below the depth cache
        // (none, post) or between the depth unit and the cache (pre, hybrid).
        if (codec.pre_cache()) {
            bind_line(cap, "codec-depth_cache", codec.to_memory, depth_cache.target);
            bind_line(cap, "depth_cache-bus", depth_cache.to_memory, bus.clients);
            codec.attach_depth_cache(&depth_cache);
            if (cap) cap->observe_drops(depth_cache);
            depth_unit.attach_codec(cap ? cap->codec_port(&codec) : &codec);
        } else {
            bind_line(cap, "depth_cache-codec", depth_cache.to_memory, codec.from_cache);
            bind_line(cap, "codec-bus", codec.to_memory, bus.clients);
            if (codec.placement_kind() == CodecUnit::Placement::Post) depth_cache.set_whole_line_memory(true);
            if (codec.post_functions()) depth_unit.attach_post_function_codec(cap ? cap->codec_port(&codec) : &codec);
        }
        if (cfg.codec.compressing()) bind_line(cap, "codec-tile_table_cache", codec.to_tile_table, tile_table_cache.target);
        bind_line(cap, "hiz_cache-bus", hiz_cache.to_memory, bus.clients);
        bind_line(cap, "tile_table_cache-bus", tile_table_cache.to_memory, bus.clients);
        bind_line(cap, "bus-memory", bus.to_memory, memory.target);
        if (cfg.lt() && memory.dram()) {  // posted writes reach the DRAM model when the bus places them
            memory.set_deferred_write_timing(true);
            bus.set_write_timing([this](uint64_t addr, const sc_time& at) {
                if (capture) return capture->write_timing(addr, at, [&] { memory.write_timing(addr, at); });
                memory.write_timing(addr, at);
            });
        }
        fast_clear(cfg);
        hiz.set_cache_residency([this](uint64_t a) { CacheModel::Slot sl; return hiz_cache.model().find(a, sl); });
        // ORACLE's view of the depth buffer and tile table as they are now (debug access).
        hiz.set_oracle(&pattern, &geo,
                       [this](uint64_t addr, uint8_t* line) { depth_debug_read(addr, line); },
                       [this](uint32_t tile) {
                           uint8_t line[64];
                           uint64_t a = map.header_addr(tile), l = a - a % 64;
                           debug_read(tile_table_cache, l, line);
                           uint32_t w;
                           std::memcpy(&w, line + (a - l), 4);
                           return TileHeader::unpack(w).clear;
                       });
        frontend.on_frame_end = [this](const sc_time& at) {
            sc_time t = max_t(at, max_t(depth_unit.last_retire(), max_t(hiz.last_retire(), raster.last_retire())));
            t = max_t(t, shader.last_retire());  // fragment shader
            sc_time end = flush(depth_cache, "top-depth_cache", t);
            end = max_t(end, flush(hiz_cache, "top-hiz_cache", t));
            end = max_t(end, flush(tile_table_cache, "top-tile_table_cache", t));
            end = max_t(end, capture ? capture->finish(bus) : bus.finish());  // the posted writes still waiting for their slots
            drain_tile_log();
            watchdog.frame_done();
            return end;
        };
        if (cfg.timing.debug_stall == "bus" && !cfg.at()) bus.debug_stall_after(64);
        bus.check_order(cfg.timing.bus_order_check);
        if (cfg.timed() && Activity::active()) {
            // Depth-unit tiles in flight: from issue to the last write of each tile.
            act_tiles_ = Activity::active()->signal("depth_unit.tiles_in_flight", Activity::Kind::Level,
                                                    "depth_unit_tiles_in_flight");
            if (cfg.lt()) {
                depth_unit.record_timing(&tile_log);
                frontend.after_triangle = [this] { drain_tile_log(); };
            }
        }
        if (cfg.at()) build_at(cfg, g);
        if (capture) capture->start(memory.data(), map);
    }

    sc_time flush(CacheBlock& c, const char* link, const sc_time& t) {
        return capture ? capture->flush(link, c, t) : c.flush(t);
    }

    // timing.mode=at: the AT blocks beside the functional ones.
    void build_at(const Config& cfg, const TileGeometry& g) {
        at_mode = true;
        at_rec = std::make_unique<AtRecorder>();
        const sc_time slot = cycles((cfg.memory.transaction_bytes + cfg.memory.bytes_per_cycle - 1) / cfg.memory.bytes_per_cycle,
                                    cfg.memory.clock_mhz);
        at_bus = std::make_unique<AtMemoryBus>("at_bus", map, slot, sc_time(cfg.memory.latency_ns, SC_NS), memory.dram());
        at_bus->set_shared_queue(cfg.memory.bus_queue_depth);
        if (cfg.timing.debug_stall == "bus") at_bus->debug_stall_after(64);
        CacheBlock* fn[kAtCaches] = {&depth_cache, &tile_table_cache, &hiz_cache};
        const uint32_t hit[kAtCaches] = {depth_cache_config(cfg, g).hit_cycles, cfg.cache.tile_table.hit_cycles,
                                         HizUnit::cache_config(cfg).hit_cycles};
        const char* names[kAtCaches] = {"at_depth_cache", "at_tile_table_cache", "at_hiz_cache"};
        for (int i = 0; i < kAtCaches; ++i) {
            fn[i]->set_at_id(AtCacheId(i));
            at_cache[i] = std::make_unique<AtCache>(names[i], size_t(fn[i]->model().sets()) * fn[i]->model().ways(), hit[i],
                                                    cfg.timing.clock_mhz, cfg.memory.transaction_bytes);
            at_cache[i]->to_bus.bind(at_bus->clients);
        }
        at_hiz = std::make_unique<AtHizStage>("at_hiz", cfg.raster.fifo_depth, cfg.hiz.latency_cycles + 1,
                                              cfg.timing.clock_mhz, at_units);
        at_depth = std::make_unique<AtDepthStage>("at_depth", cfg.ztest.fifo_depth, cfg.ztest.tiles_in_flight,
                                                  uint32_t(map.tile_count), cfg.timing.clock_mhz, at_units);
        for (int i = 0; i < kAtCaches; ++i) {
            at_hiz->to_cache[i].bind(at_cache[i]->target);
            at_depth->to_cache[i].bind(at_cache[i]->target);
        }
        at_hiz->to_depth.bind(at_depth->tiles_in);
        frontend.at_out->bind(*raster.at_in);
        raster.at_to_hiz->bind(at_hiz->tiles_in);
        at_hiz->on_issue = [this](TileTxn& t) { hiz.on_tile_at(t); };
        hiz.attach_at(at_hiz.get());
        depth_unit.attach_at(at_depth.get());
        at_depth->on_feedback = [this](const FeedbackMessage& m) { depth_unit.deliver_feedback(m); };
        if (act_tiles_ >= 0)
            at_depth->on_tile_done = [this](const sc_time& issue, const sc_time& done) {
                Activity::active()->interval(act_tiles_, issue, done);
            };
        frontend.on_frame_end = [this](const sc_time&) { return at_frame_end(); };
    }

    // AT frame end, in the front end's thread: let the pipeline drain, flush
    // the caches (functionally, recorded), replay the flush, wait for the bus.
    sc_time at_frame_end() {
        while (!(raster.at_idle() && at_hiz->idle() && at_depth->idle()))
            wait(raster.at_idle_event() | at_hiz->idle_event() | at_depth->idle_event());
        flush_job.reset();
        at_rec->swap(&flush_job);
        const sc_time now = sc_time_stamp();
        depth_cache.flush(now);
        hiz_cache.flush(now);
        tile_table_cache.flush(now);
        at_rec->swap(nullptr);
        at_depth->flush(&flush_job);
        while (!at_depth->idle()) wait(at_depth->idle_event());
        const sc_time step = sc_time(1, SC_NS);
        auto busy = [this] {
            for (auto& c : at_cache)
                if (!c->idle()) return true;
            return !at_bus->idle();
        };
        while (busy()) wait(step);
        watchdog.frame_done();
        sc_time end = max_t(sc_time_stamp(), max_t(at_bus->last_slot_end(), at_depth->last_done()));
        end = max_t(end, at_units.free_at[int(AtResource::Lanes)]);
        return end;
    }

    void report_at(nlohmann::json& flat) const {
        if (!at_mode) return;
        at_bus->report(flat);  // the AT bus's timing replaces the functional bus's (none)
        at_hiz->report(flat);
        at_depth->report(flat);
        const char* names[kAtCaches] = {"depth", "tile_table", "hiz"};
        for (int i = 0; i < kAtCaches; ++i) {
            const std::string p = std::string("at.cache.") + names[i];
            flat[p + ".accesses"] = at_cache[i]->accesses();
            flat[p + ".folded_into_outer_access"] = at_rec->folded[i];
            flat[p + ".misses"] = at_cache[i]->misses();
            flat[p + ".port_wait_ns"] = at_cache[i]->port_wait().to_seconds() * 1e9;
            flat[p + ".hits_waiting_for_fill"] = at_cache[i]->fill_merges();
            flat[p + ".mean_fill_ns"] =
                at_cache[i]->misses() ? at_cache[i]->fill_time().to_seconds() * 1e9 / double(at_cache[i]->misses()) : 0.0;
        }
    }

    void drain_tile_log() {
        if (act_tiles_ < 0) return;
        for (const auto& t : tile_log) Activity::active()->interval(act_tiles_, t.issue, t.done);
        tile_log.clear();
    }

    // A depth line as the depth unit sees it (pre-cache: decoded from the compressed cache).
    void depth_debug_read(uint64_t addr, uint8_t* line) {
        if (!codec.pre_cache()) return debug_read(depth_cache, addr, line);
        const uint32_t tile = uint32_t((addr - map.depth_base) / map.tile_bytes);
        std::vector<uint32_t> w(size_t(geo.samples_per_tile()));
        codec.debug_tile(tile, w.data());
        std::memcpy(line, reinterpret_cast<const uint8_t*>(w.data()) + (addr - map.tile_addr(tile)), kLineBytes);
    }

    static void debug_read(CacheBlock& cache, uint64_t addr, uint8_t* line) {
        // One payload for the whole read-back (constructing one allocates its extension array).
        static thread_local tlm::tlm_generic_payload gp;
        prepare_line(gp, tlm::TLM_READ_COMMAND, addr, line);
        cache.debug_access(gp);
    }

    // The clear before the frame: every tile-table header gets its clear bit
    // and every coarse entry the clear depth. Done by the previous frame's
    // clear command, so not counted as this frame's traffic.
    void fast_clear(const Config&) {
        uint8_t* m = memory.data();
        uint32_t h = TileHeader{}.pack();
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(m + map.header_addr(i), &h, 4);
        hiz.fast_clear(m);
    }
};

}  // namespace

FrameResult run_frame(const Scene& scene, const Config& cfg, const nlohmann::json& resolved, const RunOptions& opt) {
    auto wall0 = std::chrono::steady_clock::now();
    const TileGeometry geo = make_tile_geometry(cfg, scene.width, scene.height);

    std::unique_ptr<TraceRecorder> trace;
    if (opt.trace_max_events && cfg.timed()) trace = std::make_unique<TraceRecorder>(opt.trace_max_events);
    TraceRecorder::set_active(trace.get());
    std::unique_ptr<Activity> activity;
    if (cfg.timed()) activity = std::make_unique<Activity>(sc_time(cfg.timing.series_bin_ns, SC_NS), opt.vcd_max_events);
    Activity::set_active(activity.get());
    StallNote::set(nullptr);
    StallNote::progress().store(0);
    FrameResult r;
    r.width = geo.width;
    r.height = geo.height;
    r.spp = geo.spp;
    std::unique_ptr<Capture> capture;
    if (!opt.capture_dir.empty())
        capture = std::make_unique<Capture>(opt.capture_dir, opt.capture_links, cfg, resolved, scene, geo,
                                            frame_depth_globals(scene, cfg));
    auto top = std::make_unique<Top>("stochz", scene, cfg, geo, capture.get());
    AtRecorder::set_active(top->at_rec.get());
    if (opt.keep_triangles) top->frontend.keep_triangles(&r.triangles);
    if (opt.record_decisions) top->hiz.record_decisions(&r.decisions);
    top->frontend.set_progress(opt.progress);
    {
        WallWatchdog wall(cfg.timing.watchdog_ms, [] { return std::string("the frame is still running"); });
        sc_start();
    }
    TraceRecorder::set_active(nullptr);
    Activity::set_active(nullptr);
    AtRecorder::set_active(nullptr);
    if (top->watchdog.tripped() || !top->frontend.finished()) {
        std::string m = top->watchdog.tripped() ? top->watchdog.message()
                                                : std::string("stall: the kernel ran out of events at ") +
                                                      std::to_string(sc_time_stamp().to_seconds() * 1e9) +
                                                      " ns with the frame unfinished; blocked: " +
                                                      (StallNote::get() ? StallNote::get() : "unknown");
        (void)top.release();  // its front-end thread is still suspended inside a block: never destroy it
        throw StallError(m);
    }
    if (capture) capture->close();
    if (trace) r.trace_json = trace->json();
    if (activity && opt.vcd_max_events) r.vcd = activity->vcd();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

    // Read the depth buffer back from memory through the tile table and the codec.
    const uint8_t* mem = top->memory.data();
    const int n = geo.samples_per_tile();
    const uint32_t clearw = clear_word(cfg.depth.format);
    r.depth.assign(size_t(geo.width) * geo.height * geo.spp, 0);
    std::vector<uint32_t> words(static_cast<size_t>(n));
    uint64_t tiles_clear = 0, bad_headers = 0;
    const int tn = geo.n();
    for (int g = 0; g < geo.groups(); ++g)
    for (int ty = 0; ty < geo.tiles_y(); ++ty)
        for (int tx = 0; tx < geo.tiles_x(); ++tx) {
            uint64_t ti = uint64_t(geo.tile_index(tx, ty, g));
            uint32_t hw;
            std::memcpy(&hw, mem + top->map.header_addr(ti), 4);
            TileHeader h = TileHeader::unpack(hw);
            if (!TileHeader::valid_word(hw)) ++bad_headers;
            if (h.clear) {
                ++tiles_clear;
                std::fill(words.begin(), words.end(), clearw);
            } else if (!top->codec.decode(uint32_t(ti), h, mem + top->map.tile_addr(ti), words.data())) {
                ++bad_headers;
                std::fill(words.begin(), words.end(), clearw);
            }
            for (int ly = 0; ly < geo.tile_h; ++ly) {
                int py = ty * geo.tile_h + ly;
                if (py >= geo.height) break;
                for (int lx = 0; lx < geo.tile_w; ++lx) {
                    int px = tx * geo.tile_w + lx;
                    if (px >= geo.width) break;
                    for (int j = 0; j < tn; ++j)
                        r.depth[(size_t(py) * geo.width + px) * geo.spp + geo.member(g, j)] =
                            words[size_t(ly * geo.tile_w + lx) * tn + j];
                }
            }
        }
    if (bad_headers) throw std::logic_error("tile table holds malformed headers after the frame");
    // Final coarse buffer, for the HiZ images and conservativeness checks.
    r.coarse.resize(top->map.tile_count);
    for (uint64_t i = 0; i < top->map.tile_count; ++i) r.coarse[i] = top->hiz.coarse_interval(mem, uint32_t(i));

    // Culls per screen tile, summed over sample groups.
    r.hiz_culls_per_tile.assign(size_t(geo.screen_tiles()), 0);
    for (size_t i = 0; i < top->hiz.culls_per_tile().size(); ++i)
        r.hiz_culls_per_tile[i % size_t(geo.screen_tiles())] += top->hiz.culls_per_tile()[i];
    r.tile_geometry = geo;
    top->codec.survey(mem);
    r.tile_modes = top->codec.tile_modes();
    r.tile_stored_bytes = top->codec.tile_stored_bytes();
    for (int m = 0; m < 16; ++m) r.mode_names.push_back(top->codec.codec().mode_name(uint8_t(m)));
    Fnv1a64 h;
    h.update(r.depth.data(), r.depth.size() * 4);
    r.hash = h.hex();

    nlohmann::json flat;
    flat["schema"] = 1;
    flat["scene.name"] = scene.name;
    flat["scene.source"] = scene.source;
    flat["scene.triangles"] = scene.triangle_count();
    flat["scene.draws"] = scene.draws.size();
    flat["scene.width"] = geo.width;
    flat["scene.height"] = geo.height;
    flat["scene.spp"] = geo.spp;
    flat["scene.seed"] = cfg.scene.seed;
    flat["scene.effects.motion"] = scene.has_motion();
    flat["scene.effects.defocus"] = scene.has_defocus();
    flat["frame.simulated_ns"] = cfg.timed() ? top->frontend.frame_end().to_seconds() * 1e9 : 0.0;
    flat["frame.wall_s"] = wall;
    flat["frame.tiles"] = top->map.tile_count;
    flat["frame.tiles_never_written"] = tiles_clear;
    top->frontend.report(flat);
    top->raster.report(flat);
    flat["hiz.algorithm"] = cfg.hiz.algorithm;
    top->hiz.report(flat);
    top->shader.report(flat);
    top->depth_unit.report(flat);
    top->codec.report(flat);
    top->depth_cache.report(flat, "cache.depth");
    top->hiz_cache.report(flat, "cache.hiz");
    top->tile_table_cache.report(flat, "cache.tile_table");
    top->bus.report(flat);
    top->memory.report(flat);
    top->report_at(flat);
    if (capture) {
        flat["capture.links"] = capture->recorded_links();
        flat["capture.records"] = capture->records();
        flat["capture.bytes"] = capture->bytes();
    }
    if (activity) activity->report(flat);
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) == 0) flat["frame.peak_rss_kb"] = uint64_t(ru.ru_maxrss);  // Linux: kB
    flat["depth_buffer.format"] = format_name(cfg.depth.format);
    flat["depth_buffer.hash"] = r.hash;
    r.stats = nest_dotted(flat);
    r.stats["config"] = resolved;
    return r;
}

}  // namespace stochz
