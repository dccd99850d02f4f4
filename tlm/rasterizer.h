// Rasterizer: triangle setup, then the tiles of the triangle's bounding box
// in row order, each with its coverage mask, the triangle's depth function
// and its exact [zmin, zmax] over the covered samples. Throughput:
// `setup_cycles` a triangle and `samples_per_cycle` coverage tests a cycle;
// a tile leaves when the HiZ unit's FIFO accepts it.
#pragma once
#include <string>

#include <deque>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/sample_table.h"
#include "tlm/config.h"
#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {

class Rasterizer : public sc_core::sc_module {
public:
    PipeTargetSocket<TriangleTxn> triangles_in;
    PipeInitiatorSocket<TileTxn> tiles_out;

    // globals: the frame's depth-function constants (moving and defocused triangles).
    Rasterizer(sc_core::sc_module_name name, const Config& cfg, const SamplePattern& pattern,
               const TileGeometry& geo, const DepthGlobals& globals = DepthGlobals{});
    void report(nlohmann::json& stats) const;
    sc_time last_retire() const { return pipe_.last_retire(); }

    // timing.mode=at: the input FIFO is a four-phase target (BEGIN_REQ
    // carries a TriangleTxn, END_REQ when the FIFO takes a copy) drained by
    // the rasterizer's own thread, which waits out setup and coverage cycles
    // and sends each tile to the AT HiZ stage (END_REQ: its FIFO took it).
    std::unique_ptr<tlm_utils::simple_target_socket<Rasterizer>> at_in;
    std::unique_ptr<tlm_utils::simple_initiator_socket<Rasterizer>> at_to_hiz;
    bool at_idle() const { return at_fifo_.empty() && !at_parked_ && !at_busy_; }
    sc_core::sc_event& at_idle_event() { return at_idle_ev_; }

private:
    void on_triangle(TriangleTxn& t, sc_time& delay);
    void at_run();
    tlm::tlm_sync_enum at_in_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    tlm::tlm_sync_enum at_hiz_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void at_send_tile(TileTxn& tile);
    std::deque<TriangleTxn> at_fifo_;
    tlm::tlm_generic_payload* at_parked_ = nullptr;
    bool at_busy_ = false;
    sc_core::sc_event at_tri_ev_, at_hiz_end_req_ev_, at_idle_ev_;
    tlm::tlm_generic_payload at_tile_gp_;
    // A tile's setup must outlive it in the HiZ FIFO: one setup per triangle in a ring.
    std::vector<TriangleSetup> at_setups_;
    uint64_t at_triangles_ = 0;

    const SamplePattern& pattern_;
    TileGeometry geo_;
    DepthGlobals globals_;
    bool defocus6_;
    uint64_t by_kind_[kDepthFunctionKinds] = {};
    DepthFormat format_;
    bool timed_;
    bool at_mode_ = false;  // timing.mode=at: its own thread behind a four-phase FIFO (at_in)
    double clock_mhz_;
    uint32_t samples_per_cycle_;
    sc_time setup_time_;
    InOrderPipe pipe_;
    sc_time out_free_;
    TriangleSetup setup_;
    TileCoverage cov_;
    std::unique_ptr<SampleTables> tables_;
    std::vector<uint32_t> raster_words_;    // cov_.words: covered samples' depth words (hull, not AT)  // raster.traversal=hull: per-tile (t, u, v) tables of the frame
    uint64_t in_ = 0, culled_ = 0, degenerate_ = 0, outside_ = 0, no_samples_ = 0;
    int trace_ = -1;
    int act_fifo_ = -1, act_busy_ = -1;  // Activity signals (series.queue.rasterizer_fifo, VCD)
    int debug_stall_ = 0;                // timing.debug_stall test hook: 1 rasterizer, 2 rasterizer_spin
    uint32_t fifo_depth_;
    sc_core::sc_event never_;            // what a stalled FIFO waits for
    uint64_t coverage_tests_ = 0, tiles_visited_ = 0, tiles_out_ = 0, samples_covered_ = 0;
    uint64_t bound_checks_ = 0, coverage_fallbacks_ = 0;
    uint64_t tiles_hash_ = 0xcbf29ce484222325ull;  // every emitted tile: index, counts, bounds, mask
};

}  // namespace stochz
