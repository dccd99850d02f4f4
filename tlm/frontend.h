// Geometry front end: walks the scene's draws in API order, transforms and
// clips each draw's triangles (rtl_models/frontend_core.h) and streams them to
// the rasterizer, one every `cycles_per_triangle`. In LT it is the only
// thread of the pipeline: every other block reacts to the transactions it
// starts, with time carried in the annotated delays (temporal decoupling
// through a tlm_quantumkeeper). In AT it waits in simulated time and hands
// triangles to the rasterizer's own thread through the four phases
// (docs/TIMING.md). At the end it flushes the caches.
#pragma once
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <memory>

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/tlm_quantumkeeper.h>

#include "rtl_models/frontend_core.h"
#include "tlm/config.h"
#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {

class GeometryFrontEnd : public sc_core::sc_module {
public:
    PipeInitiatorSocket<TriangleTxn> triangles_out;
    // timing.mode=at: triangles go to the rasterizer's FIFO through the four
    // phases (BEGIN_REQ at the triangle's time; taken at once, or BEGIN_RESP
    // when the FIFO has room) and the front end waits in simulated time.
    std::unique_ptr<tlm_utils::simple_initiator_socket<GeometryFrontEnd>> at_out;

    GeometryFrontEnd(sc_core::sc_module_name name, const Scene& scene, const Config& cfg);

    // Called after the last triangle with the time it was accepted; returns
    // the end of the frame (after flushes).
    std::function<sc_time(const sc_time&)> on_frame_end;
    // When set, the thread runs this instead of drawing the constructor's
    // scene once: the pipeline's frame sequence (tlm/pipeline.h), which calls
    // draw() per frame and sets the frame's end itself.
    std::function<void()> program;
    // Streams a scene's draws from local time `t`, ids from 0; returns when
    // the last triangle was accepted (t if none).
    sc_time draw(const Scene& scene, sc_time t);
    // One triangle at local time `t` (LT: annotated, through the quantum
    // keeper if `keeper`; AT: waits until t, then the four phases); returns
    // when the rasterizer took it. Also the path of a user's front end.
    sc_time deliver(TriangleTxn& txn, sc_time t, bool keeper);
    void set_frame_end(const sc_time& t) { frame_end_ = t; }
    // Called after every triangle was accepted (e.g. to drain per-tile logs).
    std::function<void()> after_triangle;
    uint64_t sent() const { return sent_; }
    bool finished() const { return finished_; }
    // When the last triangle was accepted (work is scheduled until at least then).
    sc_time committed() const { return committed_; }
    // Keep the clipped triangles (for --dump triangles and the reference tests).
    void keep_triangles(std::vector<ClipTriangle>* out) { kept_ = out; }
    void set_progress(bool on) { progress_ = on; }

    sc_time frame_end() const { return frame_end_; }
    void report(nlohmann::json& stats) const;

private:
    void run();
    tlm::tlm_sync_enum at_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d);
    void at_send(TriangleTxn& txn);
    tlm::tlm_generic_payload at_gp_;
    sc_core::sc_event at_taken_ev_;
    const Scene* scene_;
    bool timed_;
    bool at_mode_ = false;  // timing.mode=at: no quantum keeper; waits in simulated time, sends on at_out
    sc_time per_triangle_;
    tlm_utils::tlm_quantumkeeper qk_;
    FrontEndStats stats_;
    std::vector<ClipTriangle>* kept_ = nullptr;
    bool progress_ = false;
    sc_time frame_end_;
    uint64_t sent_ = 0, syncs_ = 0;
    bool finished_ = false;
    sc_time committed_;
};

}  // namespace stochz
