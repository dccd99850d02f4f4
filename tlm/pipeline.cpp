#include "tlm/pipeline.h"

#include <chrono>
#include <cstring>
#include <deque>
#include <sstream>

#include "rtl_models/errors.h"
#include "rtl_models/hash.h"
#include "rtl_models/tile_table.h"
#include "tlm/activity.h"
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
#include "tlm/memory_port.h"
#include "tlm/rasterizer.h"
#include "tlm/record.h"
#include "tlm/system.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;
using nlohmann::json;

namespace {

MemoryPort::Mode port_mode(const Config& cfg) {
    return cfg.at() ? MemoryPort::Mode::At : cfg.lt() ? MemoryPort::Mode::Lt : MemoryPort::Mode::Functional;
}

// timing.mode=at: this pipeline's recorder is the active one while its
// functional cores run (several pipelines may share a simulation).
struct AtScope {
    AtRecorder* prev;
    explicit AtScope(AtRecorder* r) : prev(AtRecorder::active()) { AtRecorder::set_active(r); }
    ~AtScope() { AtRecorder::set_active(prev); }
};

// A frame's stats from the cumulative reports at its start and its end:
// counters (integers, arrays of them, time sums) are differences; a gauge
// (a level at the end, a mean, a percentile, a ratio, a configured value)
// is taken as it is at the end (docs/LIBRARY.md, "Per-frame stats").
bool gauge_key(const std::string& k) {
    const std::string last = k.substr(k.rfind('.') + 1);
    for (const char* p : {"mean", "_p50", "_p99", "_max", "min", "fraction", "_at_end", "peak"})
        if (last.find(p) != std::string::npos) return true;
    return k.rfind("codec.tiles.", 0) == 0 || k == "codec.stored_bytes" || k == "codec.compressed_bytes" ||
           k == "hiz.feedback_delay_tiles";
}

json frame_delta(const json& now, const json& before) {
    json out = json::object();
    for (auto it = now.begin(); it != now.end(); ++it) {
        const json& v = it.value();
        auto b = before.find(it.key());
        if (b == before.end() || gauge_key(it.key())) {
            out[it.key()] = v;
        } else if (v.is_number_unsigned() && b->is_number_unsigned()) {
            const uint64_t x = v.get<uint64_t>(), y = b->get<uint64_t>();
            out[it.key()] = x >= y ? x - y : x;
        } else if (v.is_number_integer() && b->is_number_integer()) {
            out[it.key()] = v.get<int64_t>() - b->get<int64_t>();
        } else if (v.is_number_float() && b->is_number()) {
            out[it.key()] = v.get<double>() - b->get<double>();
        } else if (v.is_array() && b->is_array()) {
            json a = json::array();
            for (size_t i = 0; i < v.size(); ++i) {
                const json& x = v[i];
                const json* y = i < b->size() ? &(*b)[i] : nullptr;
                if (x.is_number_unsigned() && (!y || y->is_number_unsigned()))
                    a.push_back(x.get<uint64_t>() - (y ? std::min(y->get<uint64_t>(), x.get<uint64_t>()) : 0));
                else if (x.is_number() && (!y || y->is_number()))
                    a.push_back(x.get<double>() - (y ? y->get<double>() : 0.0));
                else
                    a.push_back(x);
            }
            out[it.key()] = a;
        } else {
            out[it.key()] = v;
        }
    }
    return out;
}

}  // namespace

FrameRequest external_frame(const Scene& scene, const Config& cfg, const std::string& name) {
    FrameRequest f;
    f.name = name.empty() ? scene.name : name;
    f.globals = frame_depth_globals(scene, cfg);
    f.shaders = scene.shader_states();
    return f;
}

// The blocks and their binding (the module graph of docs/ARCHITECTURE.md),
// and the frame sequence. Created inside DepthPipeline's constructor, so
// every block is a child of the pipeline module.
struct DepthPipeline::Impl {
    DepthPipeline& self;
    const Config cfg;
    const PipelineOptions opt;
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    Scene no_scene;  // the front end's scene until the first frame
    MemoryPort port;
    CodecUnit codec;
    CacheBlock depth_cache, hiz_cache, tile_table_cache;
    DepthUnit depth_unit;
    std::vector<ShaderState> shaders;  // fragment shader: per-draw state (Fig. 13 path) of the current frame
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
    std::unique_ptr<AtCache> at_cache[kAtCaches];
    std::unique_ptr<AtHizStage> at_hiz;
    std::unique_ptr<AtDepthStage> at_depth;
    AtJob flush_job;
    Capture* capture;  // --capture: links are bound through its taps (null: bound directly)
    std::unique_ptr<ZMaskCore> zmask_rtl;  // hiz.core=rtl: the Verilated ZMASK core (tlm/hiz_zmask_rtl.h)
    tlm::tlm_generic_payload dbg_gp;  // one payload for every debug read (constructing one allocates)
    // The frame sequence.
    std::deque<FrameRequest> queue;
    std::vector<FrameResult> frames;
    FrameResult cur;
    // The HiZ and tile-table regions as read back (and the fast clear's
    // source), at their own addresses: the depth region below them is never
    // touched here (tiles are read back one at a time), so it costs no memory.
    std::unique_ptr<uint8_t[]> image;
    std::vector<uint8_t> tile_buf;
    bool all_done = false;
    size_t source_triangles = 0;
    sc_time scheduled_end;  // the current frame's end, once known (the watchdog's committed time)
    sc_time last_frame_end;  // the last frame's end (flushes and posted writes done)
    // A user's front end on triangles_in.
    bool external = false, ext_end = false;
    sc_time ext_end_time;
    uint32_t ext_next_id = 0;
    sc_event ext_ready_ev, ext_end_ev, ext_done_ev;

    Impl(DepthPipeline& s, const Config& c, const PipelineOptions& o)
        : self(s), cfg(c), opt(o), geo(make_tile_geometry(cfg, o.width, o.height)),
          map(geo, HizUnit::coarse_bytes_per_tile(cfg)), pattern(int(cfg.scene.spp), cfg.scene.seed),
          port("port", map, o.memory_base, port_mode(cfg), cfg.memory.transaction_bytes, cfg.memory.bus_queue_depth > 0),
          codec("codec", cfg, map, pattern, geo, &globals),
          depth_cache("depth_cache", depth_cache_config(cfg, geo), cfg.timing.clock_mhz, cfg.lt(),
                      cfg.memory.transaction_bytes),
          hiz_cache("hiz_cache", HizUnit::cache_config(cfg), cfg.timing.clock_mhz, cfg.lt(), cfg.memory.transaction_bytes),
          tile_table_cache("tile_table_cache", cfg.cache.tile_table, cfg.timing.clock_mhz, cfg.lt(),
                           cfg.memory.transaction_bytes),
          depth_unit("depth_unit", cfg, map, pattern, geo),
          shader("fragment_shader", cfg, pattern, geo, &shaders), hiz("hiz", cfg, map),
          raster("rasterizer", cfg, pattern, geo, globals), frontend("frontend", no_scene, cfg),
          watchdog("watchdog",
                   // A stall is no progress for longer than any quantum sync can hide it.
                   max_t(sc_time(cfg.timing.stall_ns, SC_NS), 2 * sc_time(cfg.timing.quantum_ns, SC_NS)),
                   sc_time(cfg.timing.watchdog_sim_ns, SC_NS),
                   [this] { return frontend.sent() + port.transactions() + port.responses(); },
                   [this] { return max_t(frontend.committed(), scheduled_end); },
                   [this] {
                       std::ostringstream o;
                       o << "frontend sent " << frontend.sent() << " triangles (frame " << frames.size() << ": "
                         << source_triangles << " source triangles), bus moved " << port.transactions()
                         << " transactions";
                       return o.str();
                   }),
          capture(o.capture) {
        Capture* cap = capture;
        port.out.bind(self.memory);  // hierarchical: the pipeline's memory socket is the port's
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
        // The links to the memory port keep the bus's name (CONTRACT.md): the
        // port passes them on to the bus unchanged.
        if (codec.pre_cache()) {
            bind_line(cap, "codec-depth_cache", codec.to_memory, depth_cache.target);
            bind_line(cap, "depth_cache-bus", depth_cache.to_memory, port.lines);
            codec.attach_depth_cache(&depth_cache);
            if (cap) cap->observe_drops(depth_cache);
            depth_unit.attach_codec(cap ? cap->codec_port(&codec) : &codec);
        } else {
            bind_line(cap, "depth_cache-codec", depth_cache.to_memory, codec.from_cache);
            bind_line(cap, "codec-bus", codec.to_memory, port.lines);
            if (codec.placement_kind() == CodecUnit::Placement::Post) depth_cache.set_whole_line_memory(true);
            if (codec.post_functions()) depth_unit.attach_post_function_codec(cap ? cap->codec_port(&codec) : &codec);
        }
        if (cfg.codec.compressing()) bind_line(cap, "codec-tile_table_cache", codec.to_tile_table, tile_table_cache.target);
        bind_line(cap, "hiz_cache-bus", hiz_cache.to_memory, port.lines);
        bind_line(cap, "tile_table_cache-bus", tile_table_cache.to_memory, port.lines);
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
        frontend.program = [this] { run_frames(); };
        if (cfg.timed() && Activity::active()) {
            // Depth-unit tiles in flight: from issue to the last write of each tile.
            act_tiles_ = Activity::active()->signal("depth_unit.tiles_in_flight", Activity::Kind::Level,
                                                    "depth_unit_tiles_in_flight");
            if (cfg.lt()) {
                depth_unit.record_timing(&tile_log);
                frontend.after_triangle = [this] { drain_tile_log(); };
            }
        }
        if (cfg.at()) build_at();
        if (FrameRecorder* rec = opt.record) {  // --record (tlm/record.h)
            rec->add_cache(&depth_cache, 0);
            rec->add_cache(&hiz_cache, 1);
            rec->add_cache(&tile_table_cache, 2);
            // The HiZ cache's copy of a coarse line, else memory's (LT: written data land at once).
            rec->set_coarse_reader([this](uint32_t tile) {
                return hiz.coarse_bounds_now(tile, [this](uint64_t addr, uint8_t* line) {
                    if (!hiz_cache.peek(addr, line)) port.debug_read(addr, line, kLineBytes);
                });
            });
        }
        if (capture) {  // every link is known now: the memory's image after the fast clear opens the files
            prepare_clear();
            capture->start(image.get(), map);
        }
    }

    // timing.mode=at: the AT blocks beside the functional ones.
    void build_at() {
        at_mode = true;
        at_rec = std::make_unique<AtRecorder>();
        CacheBlock* fn[kAtCaches] = {&depth_cache, &tile_table_cache, &hiz_cache};
        const uint32_t hit[kAtCaches] = {depth_cache_config(cfg, geo).hit_cycles, cfg.cache.tile_table.hit_cycles,
                                         HizUnit::cache_config(cfg).hit_cycles};
        const char* names[kAtCaches] = {"at_depth_cache", "at_tile_table_cache", "at_hiz_cache"};
        for (int i = 0; i < kAtCaches; ++i) {
            fn[i]->set_at_id(AtCacheId(i));
            at_cache[i] = std::make_unique<AtCache>(names[i], size_t(fn[i]->model().sets()) * fn[i]->model().ways(), hit[i],
                                                    cfg.timing.clock_mhz, cfg.memory.transaction_bytes);
            at_cache[i]->to_bus.bind(port.at_lines);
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
        at_hiz->on_issue = [this](TileTxn& t) {
            AtScope s(at_rec.get());
            hiz.on_tile_at(t);
        };
        hiz.attach_at(at_hiz.get());
        depth_unit.attach_at(at_depth.get());
        at_depth->on_feedback = [this](const FeedbackMessage& m) {
            AtScope s(at_rec.get());
            depth_unit.deliver_feedback(m);
        };
        if (act_tiles_ >= 0)
            at_depth->on_tile_done = [this](const sc_time& issue, const sc_time& done) {
                Activity::active()->interval(act_tiles_, issue, done);
            };
    }

    // ---- the frame sequence (in the front end's thread) ----

    void run_frames() {
        sc_time t = sc_time_stamp();
        while (!queue.empty()) {
            FrameRequest f = std::move(queue.front());
            queue.pop_front();
            const auto wall0 = std::chrono::steady_clock::now();
            const sc_time start = t;
            begin_frame(f);
            sc_time last = t;
            if (f.scene) {
                last = frontend.draw(*f.scene, t);
            } else {  // a user's front end sends the triangles on triangles_in
                external = true;
                ext_next_id = 0;
                ext_ready_ev.notify();
                if (!ext_end) StallNote::set("depth pipeline (waiting for triangles_in's frame-end write)");
                while (!ext_end) sc_core::wait(ext_end_ev);
                StallNote::set(nullptr);
                last = max_t(ext_end_time, frontend.committed());
            }
            sc_time end = at_mode ? at_frame_end() : lt_frame_end(cfg.timed() ? last : sc_time_stamp());
            if (!cfg.timed()) end = sc_time_stamp();
            // The frame is over in simulated time before it is read back
            // (LT: its flush was booked up to `end`; not a stall meanwhile).
            scheduled_end = end;
            last_frame_end = end;
            if (end > sc_time_stamp()) sc_core::wait(end - sc_time_stamp());
            finish_frame(f, start, end, std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
            if (external) {
                external = ext_end = false;
                ext_done_ev.notify();
            }
            t = end;
        }
        all_done = true;
        watchdog.frame_done();
    }

    void begin_frame(const FrameRequest& f) {
        if (!frames.empty()) {
            // Everything was flushed at the last frame's end: start cold.
            depth_cache.invalidate_all();
            hiz_cache.invalidate_all();
            tile_table_cache.invalidate_all();
            raster.begin_frame();
            hiz.begin_frame();
            codec.begin_frame();
            depth_unit.begin_frame();
        }
        cur = FrameResult{};
        cur.index = frames.size();
        cur.name = f.name;
        if (f.scene) {
            shaders = f.scene->shader_states();
            globals = frame_depth_globals(*f.scene, cfg);
            source_triangles = f.scene->triangle_count();
        } else {
            shaders = f.shaders;
            globals = f.globals;
            source_triangles = 0;
        }
        raster.set_globals(globals);
        frontend.keep_triangles(opt.keep_triangles ? &cur.triangles : nullptr);
        hiz.record_decisions(opt.record_decisions ? &cur.decisions : nullptr);
        fast_clear();
        cur.stats_flat = json::object();
        report(cur.stats_flat);  // counters at the frame's start (frame_delta)
    }

    // The clear before the frame: every tile-table header gets its clear bit
    // and every coarse entry the clear depth. Done by the previous frame's
    // clear command, so not counted as this frame's traffic: debug writes.
    void fast_clear() {
        prepare_clear();
        port.debug_write(map.hiz_base, image.get() + map.hiz_base, map.end - map.hiz_base);
    }
    void prepare_clear() {
        if (!image) image.reset(new uint8_t[map.end]);
        std::memset(image.get() + map.hiz_base, 0, map.end - map.hiz_base);
        const uint32_t h = TileHeader{}.pack();
        for (uint64_t i = 0; i < map.tile_count; ++i) std::memcpy(image.get() + map.header_addr(i), &h, 4);
        hiz.fast_clear(image.get());
    }

    sc_time lt_frame_end(const sc_time& at) {
        sc_time t = max_t(at, max_t(depth_unit.last_retire(), max_t(hiz.last_retire(), raster.last_retire())));
        t = max_t(t, shader.last_retire());  // fragment shader
        if (FrameRecorder* fr = FrameRecorder::active()) fr->frame_end();  // --record: the flush is no tile's
        sc_time end = flush(depth_cache, "top-depth_cache", t);
        end = max_t(end, flush(hiz_cache, "top-hiz_cache", t));
        end = max_t(end, flush(tile_table_cache, "top-tile_table_cache", t));
        // The posted writes still waiting for their slots: the built-in bus
        // answers the Fence with the end of the last (the capture's top-bus).
        auto fence = [&] {
            sc_time done;
            return port.fence(end, done) ? done : SC_ZERO_TIME;
        };
        end = max_t(end, capture ? capture->finish(fence) : fence());
        drain_tile_log();
        return end;
    }

    sc_time flush(CacheBlock& c, const char* link, const sc_time& t) {
        return capture ? capture->flush(link, c, t) : c.flush(t);
    }

    // AT frame end, in the front end's thread: let the pipeline drain, flush
    // the caches (functionally, recorded), replay the flush, wait for the port.
    sc_time at_frame_end() {
        while (!(raster.at_idle() && at_hiz->idle() && at_depth->idle()))
            sc_core::wait(raster.at_idle_event() | at_hiz->idle_event() | at_depth->idle_event());
        flush_job.reset();
        {
            AtScope s(at_rec.get());
            at_rec->swap(&flush_job);
            const sc_time now = sc_time_stamp();
            depth_cache.flush(now);
            hiz_cache.flush(now);
            tile_table_cache.flush(now);
            at_rec->swap(nullptr);
        }
        at_depth->flush(&flush_job);
        while (!at_depth->idle()) sc_core::wait(at_depth->idle_event());
        const sc_time step = sc_time(1, SC_NS);
        auto busy = [this] {
            for (auto& c : at_cache)
                if (!c->idle()) return true;
            return !port.at_idle();
        };
        while (busy()) sc_core::wait(step);
        sc_time end = max_t(sc_time_stamp(), at_depth->last_done());
        end = max_t(end, at_units.free_at[int(AtResource::Lanes)]);
        return end;
    }

    void finish_frame(const FrameRequest& f, const sc_time& start, const sc_time& end, double wall) {
        port.debug_read(map.hiz_base, image.get() + map.hiz_base, map.end - map.hiz_base);
        tile_buf.resize(map.tile_bytes);
        FrameResult& r = cur;
        r.width = geo.width;
        r.height = geo.height;
        r.spp = geo.spp;
        r.start_ns = start.to_seconds() * 1e9;
        r.end_ns = end.to_seconds() * 1e9;
        r.simulated_ns = cfg.timed() ? (end - start).to_seconds() * 1e9 : 0.0;  // exact for equal durations
        // Read the depth buffer back from memory through the tile table and the codec.
        const uint8_t* mem = image.get();  // HiZ and tile-table regions only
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
                    std::memcpy(&hw, mem + map.header_addr(ti), 4);
                    TileHeader h = TileHeader::unpack(hw);
                    if (!TileHeader::valid_word(hw)) ++bad_headers;
                    if (h.clear) {
                        ++tiles_clear;
                        std::fill(words.begin(), words.end(), clearw);
                    } else {
                        port.debug_read(map.tile_addr(ti), tile_buf.data(), map.tile_bytes);
                        if (!codec.decode(uint32_t(ti), h, tile_buf.data(), words.data())) {
                            ++bad_headers;
                            std::fill(words.begin(), words.end(), clearw);
                        }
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
        r.coarse.resize(map.tile_count);
        for (uint64_t i = 0; i < map.tile_count; ++i) r.coarse[i] = hiz.coarse_interval(mem, uint32_t(i));
        // Culls per screen tile, summed over sample groups.
        r.hiz_culls_per_tile.assign(size_t(geo.screen_tiles()), 0);
        for (size_t i = 0; i < hiz.culls_per_tile().size(); ++i)
            r.hiz_culls_per_tile[i % size_t(geo.screen_tiles())] += hiz.culls_per_tile()[i];
        r.tile_geometry = geo;
        codec.survey(mem);
        r.tile_modes = codec.tile_modes();
        r.tile_stored_bytes = codec.tile_stored_bytes();
        for (int m = 0; m < 16; ++m) r.mode_names.push_back(codec.codec().mode_name(uint8_t(m)));
        Fnv1a64 h;
        h.update(r.depth.data(), r.depth.size() * 4);
        r.hash = h.hex();

        json now = json::object();
        report(now);
        json flat = frame_delta(now, r.stats_flat);
        flat["schema"] = 1;
        const Scene* sc = f.scene.get();
        flat["scene.name"] = sc ? sc->name : f.name;
        flat["scene.source"] = sc ? sc->source : std::string("<triangles_in>");
        flat["scene.triangles"] = sc ? sc->triangle_count() : size_t(frontend_sent_in_frame(flat));
        flat["scene.draws"] = sc ? sc->draws.size() : shaders.size();
        flat["scene.width"] = geo.width;
        flat["scene.height"] = geo.height;
        flat["scene.spp"] = geo.spp;
        flat["scene.seed"] = cfg.scene.seed;
        flat["scene.effects.motion"] = sc ? sc->has_motion() : false;
        flat["scene.effects.defocus"] = sc ? sc->has_defocus() : globals.c1 != 0.0f || globals.c0 != 0.0f;
        flat["frame.index"] = r.index;
        flat["frame.name"] = r.name;
        flat["frame.start_ns"] = r.start_ns;
        flat["frame.end_ns"] = r.end_ns;
        flat["frame.simulated_ns"] = r.simulated_ns;
        flat["frame.wall_s"] = wall;
        flat["frame.tiles"] = map.tile_count;
        flat["frame.tiles_never_written"] = tiles_clear;
        flat["hiz.algorithm"] = cfg.hiz.algorithm;
        flat["depth_buffer.format"] = format_name(cfg.depth.format);
        flat["depth_buffer.hash"] = r.hash;
        r.stats_flat = flat;
        r.stats = nest_dotted(flat);
        if (!opt.keep_depth) r.depth.clear();
        frames.push_back(std::move(cur));
        cur = FrameResult{};
        if (self.on_frame) self.on_frame(frames.back());
    }

    static uint64_t frontend_sent_in_frame(const json& flat) {
        auto it = flat.find("frontend.triangles_sent");
        return it != flat.end() && it->is_number_unsigned() ? it->get<uint64_t>() : 0;
    }

    void report(json& flat) const {
        frontend.report(flat);
        raster.report(flat);
        flat["hiz.algorithm"] = cfg.hiz.algorithm;
        hiz.report(flat);
        shader.report(flat);
        depth_unit.report(flat);
        codec.report(flat);
        depth_cache.report(flat, "cache.depth");
        hiz_cache.report(flat, "cache.hiz");
        tile_table_cache.report(flat, "cache.tile_table");
        port.report(flat);
        if (!at_mode) return;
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

    void debug_read(CacheBlock& cache, uint64_t addr, uint8_t* line) {
        prepare_line(dbg_gp, tlm::TLM_READ_COMMAND, addr, line);
        cache.debug_access(dbg_gp);
    }

    // ---- a user's front end on triangles_in ----

    // Waits until the pipeline is in a frame fed from triangles_in; returns
    // the caller's time (LT: its annotated time, not before now).
    sc_time wait_for_external(const sc_time& at) {
        while (!external || ext_end) sc_core::wait(ext_ready_ev | ext_done_ev);
        return max_t(at, sc_time_stamp());
    }

    void input(tlm::tlm_generic_payload& gp, sc_time& delay) {
        const sc_time called = sc_time_stamp() + delay;
        if (!gp.is_write()) return gp.set_response_status(tlm::TLM_COMMAND_ERROR_RESPONSE);
        if (gp.get_byte_enable_ptr()) return gp.set_response_status(tlm::TLM_BYTE_ENABLE_ERROR_RESPONSE);
        const uint32_t len = gp.get_data_length();
        if (gp.get_address() == kTrianglesAddress) {
            if (len == 0 || len % kTriangleRecordBytes || gp.get_streaming_width() < len)
                return gp.set_response_status(tlm::TLM_BURST_ERROR_RESPONSE);
            sc_time t = wait_for_external(called);
            uint32_t words[kTriangleRecordWords];
            TriangleTxn txn;
            for (uint32_t off = 0; off < len; off += kTriangleRecordBytes) {
                std::memcpy(words, gp.get_data_ptr() + off, kTriangleRecordBytes);
                txn.tri = unpack_triangle_record(words);
                txn.id = ext_next_id++;
                if (txn.tri.draw >= shaders.size()) shaders.resize(size_t(txn.tri.draw) + 1);  // plain early Z
                t = frontend.deliver(txn, t, false);
            }
            delay = cfg.lt() && t > sc_time_stamp() ? t - sc_time_stamp() : SC_ZERO_TIME;
            return gp.set_response_status(tlm::TLM_OK_RESPONSE);
        }
        if (gp.get_address() == kFrameEndAddress) {
            const sc_time t = wait_for_external(called);
            ext_end_time = cfg.timed() ? t : sc_time_stamp();
            ext_end = true;
            ext_end_ev.notify();
            sc_core::wait(ext_done_ev);  // the frame is done and read back
            delay = SC_ZERO_TIME;
            return gp.set_response_status(tlm::TLM_OK_RESPONSE);
        }
        gp.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    }
};

DepthPipeline::DepthPipeline(sc_module_name name, const Config& cfg, const PipelineOptions& opt)
    : sc_module(name), memory("memory"), triangles_in("triangles_in") {
    if (opt.width < 1 || opt.height < 1 || opt.width > 16384 || opt.height > 16384)
        throw input_error(this->name(), "width/height", "the render target must be 1..16384 pixels a side");
    if (opt.memory_base % 4096)
        throw input_error(this->name(), "memory_base", "must be a multiple of 4096");
    impl_ = std::make_unique<Impl>(*this, cfg, opt);
    triangles_in.register_b_transport(this, &DepthPipeline::input_b_transport);
}

DepthPipeline::~DepthPipeline() = default;

uint64_t DepthPipeline::memory_base() const { return impl_->port.base(); }
uint64_t DepthPipeline::footprint(const Config& cfg, int width, int height) {
    return MemoryMap(make_tile_geometry(cfg, width, height), HizUnit::coarse_bytes_per_tile(cfg)).end;
}
uint64_t DepthPipeline::memory_bytes() const { return impl_->map.end; }
const TileGeometry& DepthPipeline::tile_geometry() const { return impl_->geo; }

void DepthPipeline::render(const Scene& scene, const std::string& name) {
    FrameRequest f;
    f.name = name.empty() ? scene.name : name;
    f.scene = std::make_shared<const Scene>(scene);
    render(std::move(f));
}

void DepthPipeline::render(FrameRequest f) {
    if (f.scene && (f.scene->width != impl_->geo.width || f.scene->height != impl_->geo.height))
        throw input_error(f.scene->source, "width/height",
                          "the scene is " + std::to_string(f.scene->width) + "x" + std::to_string(f.scene->height) +
                              ", the pipeline's render target " + std::to_string(impl_->geo.width) + "x" +
                              std::to_string(impl_->geo.height));
    impl_->queue.push_back(std::move(f));
}

const std::vector<FrameResult>& DepthPipeline::frames() const { return impl_->frames; }
std::vector<FrameResult>& DepthPipeline::frames() { return impl_->frames; }
bool DepthPipeline::finished() const { return impl_->all_done; }
bool DepthPipeline::stalled() const { return impl_->watchdog.tripped(); }
std::string DepthPipeline::stall_message() const { return impl_->watchdog.message(); }
void DepthPipeline::report(nlohmann::json& flat) const { impl_->report(flat); }

nlohmann::json DepthPipeline::record_layout() const {
    Impl& m = *impl_;  // the codec's names are not const accessors
    const TileGeometry& g = m.geo;
    nlohmann::json caches = nlohmann::json::array();
    const std::pair<const char*, const CacheBlock*> cs[3] = {
        {"depth", &m.depth_cache}, {"hiz", &m.hiz_cache}, {"tile_table", &m.tile_table_cache}};
    for (const auto& c : cs)
        caches.push_back({{"name", c.first}, {"line_bytes", c.second->model().line_bytes()},
                          {"sets", c.second->model().sets()}, {"ways", c.second->model().ways()}});
    std::vector<int> members(g.members, g.members + g.spp);
    std::vector<std::string> mode_names;
    for (int k = 0; k < 16; ++k) mode_names.push_back(m.codec.codec().mode_name(uint8_t(k)));
    return {{"width", g.width},
            {"height", g.height},
            {"spp", g.spp},
            {"tile", {{"width", g.tile_w}, {"height", g.tile_h}, {"samples_per_pixel", g.n()}, {"groups", g.groups()},
                      {"tiles_x", g.tiles_x()}, {"tiles_y", g.tiles_y()}, {"tile_count", g.tile_count()},
                      {"samples_per_tile", g.samples_per_tile()}, {"bytes", g.tile_bytes()}, {"members", members}}},
            {"memory_map", {{"depth_base", m.map.depth_base}, {"hiz_base", m.map.hiz_base},
                            {"tile_table_base", m.map.tile_table_base}, {"end", m.map.end},
                            {"hiz_bytes_per_tile", m.map.hiz_bytes}, {"header_bytes", 4}}},
            {"caches", caches},
            {"transaction_bytes", m.cfg.memory.transaction_bytes},
            {"depth_format", format_name(m.cfg.depth.format)},
            {"clear_word", clear_word(m.cfg.depth.format)},
            {"codec", {{"name", m.cfg.codec.name}, {"placement", m.codec.placement()}, {"mode_names", mode_names}}},
            {"hiz_algorithm", m.cfg.hiz.algorithm},
            {"frame_end", m.last_frame_end.value()}};
}

void DepthPipeline::input_b_transport(tlm::tlm_generic_payload& gp, sc_time& delay) { impl_->input(gp, delay); }

}  // namespace stochz
