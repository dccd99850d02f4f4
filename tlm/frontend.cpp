#include "tlm/frontend.h"

#include <chrono>
#include <cstdio>

#include "tlm/at_pipeline.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;

GeometryFrontEnd::GeometryFrontEnd(sc_module_name name, const Scene& scene, const Config& cfg)
    : sc_module(name), triangles_out("triangles_out"), scene_(&scene), timed_(cfg.timed()), at_mode_(cfg.at()),
      per_triangle_(cycles(cfg.frontend.cycles_per_triangle, cfg.timing.clock_mhz)) {
    tlm_utils::tlm_quantumkeeper::set_global_quantum(sc_time(cfg.timing.quantum_ns, SC_NS));
    qk_.reset();
    if (at_mode_) {
        at_out = std::make_unique<tlm_utils::simple_initiator_socket<GeometryFrontEnd>>("at_out");
        at_out->register_nb_transport_bw(this, &GeometryFrontEnd::at_bw);
    }
    SC_HAS_PROCESS(GeometryFrontEnd);
    SC_THREAD(run);
}

void GeometryFrontEnd::run() {
    if (program) {  // a frame sequence (tlm/pipeline.h) drives draw() and deliver()
        program();
        finished_ = true;
        return;
    }
    const sc_time t = draw(*scene_, sc_time_stamp());
    frame_end_ = on_frame_end ? on_frame_end(timed_ ? t : sc_time_stamp()) : t;
    finished_ = true;
}

sc_time GeometryFrontEnd::draw(const Scene& scene, sc_time t) {
    using clock = std::chrono::steady_clock;
    const auto wall0 = clock::now();
    auto last_print = wall0;
    bool printed = false;
    const size_t total = scene.triangle_count();
    size_t source_done = 0;
    std::vector<ClipTriangle> batch;
    TriangleTxn txn;
    uint32_t id = 0;
    for (size_t d = 0; d < scene.draws.size(); ++d) {
        batch.clear();
        transform_and_clip_draw(scene, d, batch, stats_);
        const size_t draw_base = source_done, draw_tris = scene.draws[d].mesh->triangle_count();
        source_done += draw_tris;
        for (size_t bi = 0; bi < batch.size(); ++bi) {
            txn.tri = batch[bi];
            txn.id = id++;
            if (timed_) t += per_triangle_;
            t = deliver(txn, t, true);
            if (progress_ && (sent_ & 1023) == 0) {
                auto now = clock::now();
                if (now - wall0 > std::chrono::seconds(2) && now - last_print > std::chrono::milliseconds(250)) {
                    // Position inside the current draw, in source triangles.
                    size_t at = draw_base + (batch.empty() ? 0 : bi * draw_tris / batch.size());
                    std::fprintf(stderr, "\rstochz: %zu/%zu source triangles (%.0f%%)", at, total,
                                 total ? 100.0 * double(at) / double(total) : 100.0);
                    last_print = now;
                    printed = true;
                }
            }
        }
    }
    if (printed) std::fprintf(stderr, "\rstochz: %zu/%zu source triangles, flushing caches\n", total, total);
    return t;
}

sc_time GeometryFrontEnd::deliver(TriangleTxn& txn, sc_time t, bool keeper) {
    if (kept_) kept_->push_back(txn.tri);
    sc_time delay = timed_ && !at_mode_ ? t - sc_time_stamp() : SC_ZERO_TIME;
    if (at_mode_) {
        if (t > sc_time_stamp()) wait(t - sc_time_stamp());
        at_send(txn);
    } else {
        triangles_out.send(txn, delay);
    }
    ++sent_;
    StallNote::progress().store(sent_, std::memory_order_relaxed);
    if (after_triangle) after_triangle();
    if (at_mode_) {
        t = sc_time_stamp();  // taken by the rasterizer's FIFO
        committed_ = t;
    } else if (timed_) {
        t = sc_time_stamp() + delay;  // accepted by the rasterizer
        committed_ = max_t(committed_, t);
        if (keeper) {
            qk_.set(t - sc_time_stamp());
            if (qk_.need_sync()) {
                ++syncs_;
                qk_.sync();
            }
        }
    }
    return t;
}

void GeometryFrontEnd::at_send(TriangleTxn& txn) {
    AtItemExtension* e = at_gp_.get_extension<AtItemExtension>();
    if (!e) {
        e = new AtItemExtension;
        at_gp_.set_extension(e);
    }
    e->item = &txn;
    tlm::tlm_phase ph = tlm::BEGIN_REQ;
    sc_time d = SC_ZERO_TIME;
    tlm::tlm_sync_enum s = (*at_out)->nb_transport_fw(at_gp_, ph, d);
    if (s == tlm::TLM_COMPLETED) return;
    if (s != tlm::TLM_ACCEPTED) SC_REPORT_FATAL(name(), "unsupported rasterizer return path");
    wait(at_taken_ev_);  // the FIFO is full: back-pressure
}

tlm::tlm_sync_enum GeometryFrontEnd::at_bw(tlm::tlm_generic_payload&, tlm::tlm_phase& ph, sc_time&) {
    if (ph != tlm::BEGIN_RESP) SC_REPORT_FATAL(name(), "unexpected phase from the rasterizer");
    at_taken_ev_.notify();
    return tlm::TLM_COMPLETED;
}

void GeometryFrontEnd::report(nlohmann::json& st) const {
    st["frontend.triangles_sent"] = sent_;
    st["frontend.clip.trivially_accepted"] = stats_.clip.trivially_accepted;
    st["frontend.clip.trivially_rejected"] = stats_.clip.trivially_rejected;
    st["frontend.clip.clipped"] = stats_.clip.clipped;
    st["frontend.non_finite_dropped"] = stats_.non_finite;
    st["frontend.moving_unclipped"] = stats_.moving;
    st["frontend.moving_rejected"] = stats_.moving_rejected;
    st["frontend.defocused"] = stats_.defocused;
    st["frontend.quantum_syncs"] = syncs_;
}

}  // namespace stochz
