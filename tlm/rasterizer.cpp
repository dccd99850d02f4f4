#include "tlm/rasterizer.h"

#include <algorithm>
#include <stdexcept>

#include "tlm/activity.h"
#include "tlm/trace.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;

Rasterizer::Rasterizer(sc_module_name name, const Config& cfg, const SamplePattern& pattern,
                       const TileGeometry& geo, const DepthGlobals& globals)
    : sc_module(name), triangles_in("triangles_in"), tiles_out("tiles_out"), pattern_(pattern), geo_(geo),
      globals_(globals), defocus6_(cfg.raster.defocus_coefficients == 6),
      format_(cfg.depth.format), timed_(cfg.timed()), at_mode_(cfg.at()), clock_mhz_(cfg.timing.clock_mhz),
      samples_per_cycle_(cfg.raster.samples_per_cycle),
      setup_time_(cycles(cfg.raster.setup_cycles, cfg.timing.clock_mhz)),
      pipe_(cfg.raster.fifo_depth, 1, cycles(1, cfg.timing.clock_mhz)), debug_stall_(cfg.timing.debug_stall == "rasterizer" ? 1 : cfg.timing.debug_stall == "rasterizer_spin" ? 2 : 0),
      fifo_depth_(cfg.raster.fifo_depth) {
    triangles_in.on_receive([this](TriangleTxn& t, sc_time& d) { on_triangle(t, d); });
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    if (timed_ && Activity::active()) {
        act_fifo_ = Activity::active()->signal("rasterizer.fifo", Activity::Kind::Level, "rasterizer_fifo");
        act_busy_ = Activity::active()->signal("rasterizer.busy", Activity::Kind::Busy);
    }
}

void Rasterizer::on_triangle(TriangleTxn& txn, sc_time& delay) {
    if (debug_stall_ && in_ >= fifo_depth_) {
        // Test hook: the input FIFO fills and never drains. The sender's
        // transport never returns; the watchdog must stop the frame.
        if (debug_stall_ == 1) {
            StallNote::set("rasterizer (input FIFO full and never drains: timing.debug_stall=rasterizer)");
            wait(never_);
        } else {
            StallNote::set("rasterizer (spinning without returning to the kernel: timing.debug_stall=rasterizer_spin)");
            for (volatile uint64_t spin = 0;; spin = spin + 1) {}
        }
    }
    const sc_time now = sc_time_stamp();
    const sc_time accepted = timed_ ? pipe_.accept(at_mode_ ? txn.at_arrival : now + delay) : now;
    sc_time t = timed_ ? pipe_.issue(accepted, out_free_) + setup_time_ : now;
    const sc_time started = t - setup_time_;
    ++in_;
    SetupResult res = setup_triangle(txn.tri, geo_, format_, setup_, &globals_, defocus6_);
    if (res != SetupResult::Ok) {
        switch (res) {
            case SetupResult::Culled: ++culled_; break;
            case SetupResult::Degenerate: ++degenerate_; break;
            case SetupResult::OutsideScreen: ++outside_; break;
            default: break;
        }
    } else {
        ++by_kind_[setup_.stochastic ? int(setup_.fn.kind) : 0];
        bool any = false;
        const int tx0 = setup_.px0 / geo_.tile_w, tx1 = setup_.px1 / geo_.tile_w;
        const int ty0 = setup_.py0 / geo_.tile_h, ty1 = setup_.py1 / geo_.tile_h;
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
            for (int g = 0; g < geo_.groups(); ++g) {
                ++tiles_visited_;
                if (timed_) {
                    // Coverage tests of the bbox part inside this tile.
                    int w = std::min(setup_.px1, (tx + 1) * geo_.tile_w - 1) - std::max(setup_.px0, tx * geo_.tile_w) + 1;
                    int h = std::min(setup_.py1, (ty + 1) * geo_.tile_h - 1) - std::max(setup_.py0, ty * geo_.tile_h) + 1;
                    uint64_t tests = uint64_t(w) * h * geo_.n();
                    t += cycles(double((tests + samples_per_cycle_ - 1) / samples_per_cycle_), clock_mhz_);
                }
                bool hit = rasterize_tile(setup_, pattern_, geo_, format_, tx, ty, cov_, g);
                coverage_tests_ += uint64_t(cov_.tested);
                if (!hit) continue;
                any = true;
                ++tiles_out_;
                samples_covered_ += uint64_t(cov_.covered);
                TileTxn tile;
                tile.setup = &setup_;
                tile.cov = &cov_;
                tile.tile_index = uint32_t(geo_.tile_index(tx, ty, g));
                tile.triangle_id = txn.id;
                sc_time d = timed_ && !at_mode_ ? t - now : SC_ZERO_TIME;
                tile.at_arrival = t;
                tiles_out.send(tile, d);
                if (at_mode_) t = max_t(t, tile.at_accepted);
                else if (timed_) t = max_t(t, now + d);  // blocked until HiZ accepted it
            }
        if (!any) ++no_samples_;
    }
    if (timed_) {
        out_free_ = t;
        pipe_.retire(t);
        if (trace_ >= 0) TraceRecorder::active()->complete(trace_, "triangle", started, t, txn.id);
        if (act_fifo_ >= 0) {
            Activity::active()->interval(act_fifo_, accepted, started);  // waiting in the input FIFO
            Activity::active()->interval(act_busy_, started, t);
        }
    }
    txn.at_accepted = accepted;
    delay = timed_ && !at_mode_ ? accepted - now : SC_ZERO_TIME;
}

void Rasterizer::report(nlohmann::json& st) const {
    st["raster.triangles_in"] = in_;
    st["raster.triangles_culled"] = culled_ + degenerate_ + outside_;
    st["raster.triangles_backface_culled"] = culled_;
    st["raster.triangles_degenerate"] = degenerate_;
    st["raster.triangles_outside"] = outside_;
    st["raster.triangles_without_samples"] = no_samples_;
    st["raster.tiles_visited"] = tiles_visited_;
    st["raster.tiles_out"] = tiles_out_;
    st["raster.samples_covered"] = samples_covered_;
    st["raster.coverage_tests"] = coverage_tests_;
    // Triangles by the path (depth-function descriptor) they took.
    for (int k = 0; k < kDepthFunctionKinds; ++k)
        st[std::string("raster.triangles_by_function.") + depth_function_name(DepthFunctionKind(k))] = by_kind_[k];
}

}  // namespace stochz
