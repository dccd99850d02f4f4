#include "tlm/rasterizer.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "tlm/activity.h"
#include "tlm/at_pipeline.h"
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
    if (cfg.raster.traversal == "hull") {
        tables_ = std::make_unique<SampleTables>(pattern_, geo_, size_t(cfg.raster.sample_table_mb) << 20);
        if (!at_mode_) {  // AT queues copies of the tile: its words would be overwritten by the next one
            raster_words_.resize(size_t(geo_.samples_per_tile()));
            cov_.words = raster_words_.data();
        }
    }
    triangles_in.on_receive([this](TriangleTxn& t, sc_time& d) { on_triangle(t, d); });
    if (at_mode_) {
        at_in = std::make_unique<tlm_utils::simple_target_socket<Rasterizer>>("at_in");
        at_to_hiz = std::make_unique<tlm_utils::simple_initiator_socket<Rasterizer>>("at_to_hiz");
        at_in->register_nb_transport_fw(this, &Rasterizer::at_in_fw);
        at_to_hiz->register_nb_transport_bw(this, &Rasterizer::at_hiz_bw);
        at_setups_.resize(size_t(cfg.raster.fifo_depth) + 2);
        SC_HAS_PROCESS(Rasterizer);
        SC_THREAD(at_run);
    }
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
    // AT: this runs in the rasterizer's own thread, at the triangle's start;
    // time passes by waits (below), the setup is one of a ring (at_setups_).
    TriangleSetup& setup = at_mode_ ? at_setups_[size_t(at_triangles_ % at_setups_.size())] : setup_;
    const sc_time accepted = at_mode_ ? txn.at_accepted : timed_ ? pipe_.accept(now + delay) : now;
    sc_time t = at_mode_ ? now + setup_time_ : timed_ ? pipe_.issue(accepted, out_free_) + setup_time_ : now;
    const sc_time started = t - setup_time_;
    ++in_;
    bool sent_any = false;
    SetupResult res = setup_triangle(txn.tri, geo_, format_, setup, &globals_, defocus6_, tables_.get());
    if (res != SetupResult::Ok) {
        switch (res) {
            case SetupResult::Culled: ++culled_; break;
            case SetupResult::Degenerate: ++degenerate_; break;
            case SetupResult::OutsideScreen: ++outside_; break;
            default: break;
        }
    } else {
        ++by_kind_[setup.stochastic ? int(setup.fn.kind) : 0];
        bool any = false;
        const int tx0 = setup.px0 / geo_.tile_w, tx1 = setup.px1 / geo_.tile_w;
        const int ty0 = setup.py0 / geo_.tile_h, ty1 = setup.py1 / geo_.tile_h;
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
            for (int g = 0; g < geo_.groups(); ++g) {
                ++tiles_visited_;
                if (timed_) {
                    // Coverage tests of the bbox part inside this tile.
                    int w = std::min(setup.px1, (tx + 1) * geo_.tile_w - 1) - std::max(setup.px0, tx * geo_.tile_w) + 1;
                    int h = std::min(setup.py1, (ty + 1) * geo_.tile_h - 1) - std::max(setup.py0, ty * geo_.tile_h) + 1;
                    uint64_t tests = uint64_t(w) * h * geo_.n();
                    t += cycles(double((tests + samples_per_cycle_ - 1) / samples_per_cycle_), clock_mhz_);
                }
                bool hit = rasterize_tile(setup, pattern_, geo_, format_, tx, ty, cov_, g);
                coverage_tests_ += uint64_t(cov_.tested);
                bound_checks_ += uint64_t(cov_.bound_checks);
                coverage_fallbacks_ += uint64_t(cov_.fallbacks);
                if (!hit) continue;
                any = true;
                ++tiles_out_;
                samples_covered_ += uint64_t(cov_.covered);
                {   // raster.tiles_hash: what leaves the rasterizer, tile by tile (traversals must agree);
                    // FNV-1a's step on 64-bit words (bytes would cost ~0.1 us a 16 spp tile)
                    auto mix = [this](uint64_t w) { tiles_hash_ = (tiles_hash_ ^ w) * 0x100000001b3ull; };
                    mix(uint64_t(geo_.tile_index(tx, ty, g)) << 32 | uint32_t(cov_.covered));
                    mix(uint64_t(cov_.zmin_key) << 32 | cov_.zmax_key);
                    mix(uint64_t(cov_.full));
                    for (int wi = 0; wi < (geo_.samples_per_tile() + 63) / 64; ++wi) mix(cov_.mask.w[wi]);
                }
                TileTxn tile;
                tile.setup = &setup;
                tile.cov = &cov_;
                tile.tile_index = uint32_t(geo_.tile_index(tx, ty, g));
                if (cov_.has_words && !at_mode_) tile.raster_words = cov_.words;
                tile.triangle_id = txn.id;
                if (at_mode_) {  // reach the tile's time, then until HiZ's FIFO took it
                    if (t > sc_time_stamp()) wait(t - sc_time_stamp());
                    at_send_tile(tile);
                    t = max_t(t, sc_time_stamp());
                    sent_any = true;
                    continue;
                }
                sc_time d = timed_ ? t - now : SC_ZERO_TIME;
                tiles_out.send(tile, d);
                if (timed_) t = max_t(t, now + d);  // blocked until HiZ accepted it
            }
        if (!any) ++no_samples_;
    }
    if (at_mode_) {
        if (t > sc_time_stamp()) wait(t - sc_time_stamp());  // the last coverage cycles
        if (sent_any) ++at_triangles_;  // its setup stays in the ring while its tiles wait at HiZ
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
    delay = timed_ && !at_mode_ ? accepted - now : SC_ZERO_TIME;
}

tlm::tlm_sync_enum Rasterizer::at_in_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time&) {
    if (ph != tlm::BEGIN_REQ) SC_REPORT_FATAL(name(), "unexpected phase");
    if (at_fifo_.size() < fifo_depth_ && !at_parked_) {
        at_fifo_.push_back(*static_cast<const TriangleTxn*>(gp.get_extension<AtItemExtension>()->item));
        at_fifo_.back().at_accepted = sc_time_stamp();
        at_tri_ev_.notify();
        return tlm::TLM_COMPLETED;  // taken at once
    }
    at_parked_ = &gp;  // FIFO full: taken (BEGIN_RESP, END_REQ implied) when the next triangle starts
    return tlm::TLM_ACCEPTED;
}

void Rasterizer::at_run() {
    for (;;) {
        while (at_fifo_.empty()) wait(at_tri_ev_);
        TriangleTxn txn = at_fifo_.front();
        at_fifo_.pop_front();
        if (at_parked_) {
            tlm::tlm_generic_payload* p = at_parked_;
            at_parked_ = nullptr;
            at_fifo_.push_back(*static_cast<const TriangleTxn*>(p->get_extension<AtItemExtension>()->item));
            at_fifo_.back().at_accepted = sc_time_stamp();
            tlm::tlm_phase ph = tlm::BEGIN_RESP;
            sc_time d = SC_ZERO_TIME;
            (*at_in)->nb_transport_bw(*p, ph, d);
        }
        at_busy_ = true;
        sc_time d = SC_ZERO_TIME;
        on_triangle(txn, d);
        at_busy_ = false;
        if (at_idle()) at_idle_ev_.notify();
    }
}

void Rasterizer::at_send_tile(TileTxn& tile) {
    AtItemExtension* e = at_tile_gp_.get_extension<AtItemExtension>();
    if (!e) {
        e = new AtItemExtension;
        at_tile_gp_.set_extension(e);
    }
    e->item = &tile;
    tlm::tlm_phase ph = tlm::BEGIN_REQ;
    sc_time d = SC_ZERO_TIME;
    tlm::tlm_sync_enum s = (*at_to_hiz)->nb_transport_fw(at_tile_gp_, ph, d);
    if (s == tlm::TLM_COMPLETED) return;
    if (s != tlm::TLM_ACCEPTED) SC_REPORT_FATAL(name(), "unsupported HiZ-stage return path");
    wait(at_hiz_end_req_ev_);  // back-pressure (not a stall's cause: no StallNote)
}

tlm::tlm_sync_enum Rasterizer::at_hiz_bw(tlm::tlm_generic_payload&, tlm::tlm_phase& ph, sc_time&) {
    if (ph != tlm::BEGIN_RESP) SC_REPORT_FATAL(name(), "unexpected phase from the HiZ stage");
    at_hiz_end_req_ev_.notify();
    return tlm::TLM_COMPLETED;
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
    {
        char buf[24];
        std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(tiles_hash_));
        st["raster.tiles_hash"] = buf;
    }
    st["raster.samples_covered"] = samples_covered_;
    st["raster.coverage_tests"] = coverage_tests_;
    st["raster.bound_checks"] = bound_checks_;            // hull: samples checked against a time bin's polygon
    st["raster.coverage_fallbacks"] = coverage_fallbacks_;  // hull: fp32 test too close to call, decided in double
    st["raster.sample_table_builds"] = tables_ ? tables_->builds() : 0;
    // Triangles by the path (depth-function descriptor) they took.
    for (int k = 0; k < kDepthFunctionKinds; ++k)
        st[std::string("raster.triangles_by_function.") + depth_function_name(DepthFunctionKind(k))] = by_kind_[k];
}

}  // namespace stochz
