// AT pipeline stages (timing.mode=at; tlm/at_job.h explains the split
// between the functional cores and these timed blocks).
//
// AtHizStage: the HiZ unit's issue and its `hiz.latency_cycles + 1` tests in
//   flight. The rasterizer hands it tile k at its (absolute) arrival time; the
//   input FIFO (raster.fifo_depth) accepts it once tile k - depth has issued;
//   a tile issues one cycle after the previous one when a test slot is free.
//   The HiZ test itself (functional) runs at that instant, in the front end's
//   thread, so feedback that has arrived by then is applied. The slot then
//   replays the tile's coarse-entry accesses on the AT HiZ cache, waits the
//   HiZ latency (and late-Z shading), and forwards surviving tiles to the
//   depth stage in issue order; the slot is free when the depth stage's
//   FIFO has taken the tile (END_REQ: back-pressure).
// AtDepthStage: the depth unit's FIFO (ztest.fifo_depth), in-order issue one
//   a cycle, `ztest.tiles_in_flight` tile contexts and the tile scoreboard
//   (a tile waits until the previous in-flight access to the same depth tile
//   is done). A context replays the tile's header read, line reads (or
//   compressed load and decompressor), the depth-test ALUs
//   (ztest.samples_per_cycle), and the writes, on the AT depth and
//   tile-table caches. When it is done, its feedback messages leave for HiZ
//   (arriving hiz.feedback_latency_ns later) and the early-Z shader lanes
//   shade its passing samples. It also replays the caches' flush at the end.
// Both run jobs with AtJobRunner: ops go out as BEGIN_REQ on the socket of
// their cache, one at a time per socket (the next after END_REQ); barriers
// wait for the waited-on responses, then occupy their unit (booked in
// simulated-time order, first come first served).
#pragma once
#include <deque>
#include <functional>
#include <memory>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/peq_with_cb_and_phase.h>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "tlm/at_cache.h"
#include "tlm/at_job.h"
#include "tlm/payloads.h"
#include "tlm/timing.h"

namespace stochz {

// Units shared by the stages, booked first come first served in simulated
// time (calls arrive in time order: there is no temporal decoupling in AT).
struct AtUnits {
    sc_core::sc_time free_at[5];
    sc_core::sc_time busy[5];
    sc_core::sc_time book(AtResource r, const sc_core::sc_time& now, const sc_core::sc_time& occupancy) {
        sc_core::sc_time& f = free_at[int(r)];
        const sc_core::sc_time start = max_t(now, f);
        f = start + occupancy;
        busy[int(r)] += occupancy;
        return start;
    }
};

// Runs jobs' items over one initiator socket per cache.
class AtJobRunner : public sc_core::sc_module {
public:
    tlm_utils::simple_initiator_socket_tagged<AtJobRunner> to_cache[kAtCaches];

    AtJobRunner(sc_core::sc_module_name name, int contexts, AtUnits& units);
    int free_contexts() const { return int(free_ctx_.size()); }
    int contexts() const { return int(ctx_.size()); }

protected:
    // A free context (there must be one), then `job` on it from item `from`;
    // on_stop() is called when the context reaches item `until` with no
    // waited-on response outstanding.
    int take_context();
    void run(int ctx, AtJob* job, uint32_t from, uint32_t until);
    void resume(int ctx, uint32_t until);  // continue a stopped context
    void release(int ctx);                 // the context is free again
    // The stage is done with the job: it is reused once its last access is answered.
    void retire_job(AtJob* job);
    virtual void recycle(AtJob* job) = 0;
    AtJob* job_of(int ctx) const { return ctx_[size_t(ctx)].job; }
    virtual void on_stop(int ctx) = 0;
    // A barrier may wait for its turn (the depth unit computes tiles in issue
    // order): false parks the context until continue_at_barrier().
    virtual bool barrier_ready(int, const AtItem&) { return true; }
    virtual void barrier_booked(int, const AtItem&) {}
    void continue_at_barrier(int ctx) { advance(ctx); }
    AtUnits& units_;

private:
    struct Ctx {
        AtJob* job = nullptr;
        uint32_t pos = 0, until = 0, pending = 0;
        bool blocked = false;  // at a barrier or the stop point, waiting for responses
        tlm::tlm_generic_payload token;
    };
    struct Port {
        std::deque<tlm::tlm_generic_payload*> q;
        bool busy = false;  // a BEGIN_REQ awaits its END_REQ
        tlm::tlm_generic_payload token;
    };
    void advance(int ctx);
    void send(int port);
    tlm::tlm_sync_enum nb_transport_bw(int port, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void wake_cb(tlm::tlm_generic_payload& token, const tlm::tlm_phase& ph);
    std::vector<Ctx> ctx_;
    std::vector<int> free_ctx_;
    Port ports_[kAtCaches];
    AtPool<tlm::tlm_generic_payload> payloads_;
    tlm_utils::peq_with_cb_and_phase<AtJobRunner> wake_;
};

class AtDepthStage;

// A pipeline payload (triangle or tile) carried by a tlm_generic_payload on
// the AT links front end -> rasterizer -> HiZ stage; the target copies it
// when it takes it (END_REQ).
struct AtItemExtension : tlm::tlm_extension<AtItemExtension> {
    void* item = nullptr;
    tlm::tlm_extension_base* clone() const override { return new AtItemExtension(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { item = static_cast<const AtItemExtension&>(e).item; }
};

class AtHizStage : public AtJobRunner {
public:
    // From the rasterizer: BEGIN_REQ carries a TileTxn (AtItemExtension).
    // The FIFO takes a copy with its coverage: at once (TLM_COMPLETED on the
    // return path) or, when full, once a tile issues (BEGIN_RESP on the
    // backward path, END_REQ implied). The rasterizer waits until then.
    tlm_utils::simple_target_socket<AtHizStage> tiles_in;
    tlm_utils::simple_initiator_socket<AtHizStage> to_depth;

    AtHizStage(sc_core::sc_module_name name, uint32_t fifo_depth, uint32_t tests_in_flight, double clock_mhz,
               AtUnits& units);

    // Called when a tile issues, with the job to record into: runs the HiZ
    // unit's functional test (and, through it, the shader and depth unit),
    // which ends with launch(job).
    std::function<void(TileTxn&)> on_issue;
    AtJob* issuing_job() const { return issuing_; }
    void launch(AtJob* job);
    bool idle() const { return free_contexts() == contexts() && parked_.empty() && fifo_.empty() && !in_parked_; }
    sc_core::sc_event& idle_event() { return idle_ev_; }
    void report(nlohmann::json& st) const;

private:
    void on_stop(int ctx) override;
    void recycle(AtJob* job) override { jobs_.give(job); }
    void forward_ready();
    void after_forward(int ctx);
    tlm::tlm_sync_enum depth_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void finish(int ctx);
    tlm::tlm_sync_enum in_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void try_issue();
    struct Entry { TileTxn tile; TileCoverage cov; };
    void take(tlm::tlm_generic_payload& gp);  // into the FIFO
    std::deque<Entry> fifo_;
    tlm::tlm_generic_payload* in_parked_ = nullptr;  // FIFO full: END_REQ held back
    Entry issuing_entry_;
    AtJob* issuing_ = nullptr;
    sc_core::sc_event issue_ev_;
    struct Slot { uint64_t seq = 0; bool forwarded = false; sc_core::sc_time issued; };
    int trace_ = -1;
    AtPool<tlm::tlm_generic_payload> forwards_;
    sc_core::sc_time cycle_, last_issue_;
    bool have_issue_ = false;
    uint32_t fifo_depth_;
    sc_core::sc_event idle_ev_;
    std::vector<Slot> slots_;              // per context
    AtPool<AtJob> jobs_;
    uint64_t seq_ = 0, next_forward_ = 0;
    std::vector<int> parked_;              // contexts at their forward point, waiting for their turn
    bool depth_req_out_ = false;           // a tile awaits the depth stage's END_REQ
    sc_core::sc_time fwd_from_;
    uint64_t tiles_ = 0, slot_waits_ = 0, fifo_full_ = 0;
    sc_core::sc_time forward_wait_;
    bool slot_wait_counted_ = false;
};

class AtDepthStage : public AtJobRunner {
public:
    tlm_utils::simple_target_socket<AtDepthStage> tiles_in;

    AtDepthStage(sc_core::sc_module_name name, uint32_t fifo_depth, uint32_t tiles_in_flight, uint32_t tile_count,
                 double clock_mhz, AtUnits& units);
    AtJob* new_job();
    // Delivered when a tile is done: feedback message, its delay to HiZ.
    std::function<void(const FeedbackMessage&)> on_feedback;
    // Issue and done of every tile (the depth-unit occupancy series).
    std::function<void(const sc_core::sc_time&, const sc_core::sc_time&)> on_tile_done;
    // The caches' flush at the frame's end (a job of posted write-backs).
    void flush(AtJob* job);
    bool idle() const { return fifo_.empty() && !parked_ && busy_tiles_ == 0 && flush_ctx_ < 0; }
    sc_core::sc_event& idle_event() { return idle_ev_; }
    sc_core::sc_time last_done() const { return last_done_; }
    void report(nlohmann::json& st) const;

private:
    tlm::tlm_sync_enum nb_transport_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void on_stop(int ctx) override;
    void recycle(AtJob* job) override { jobs_.give(job); }
    // The depth-test ALUs take tiles in issue order, as the LT depth unit does.
    bool barrier_ready(int ctx, const AtItem& it) override;
    void barrier_booked(int ctx, const AtItem& it) override;
    void pass_compute_turn(uint64_t seq);
    std::unordered_set<uint64_t> compute_skipped_;
    bool arrive(tlm::tlm_generic_payload& gp);  // into the FIFO (true) or parked
    void in_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);
    uint64_t next_compute_ = 0;
    // Tiles retire in issue order (as LT's InOrderPipe): tile k + tiles_in_flight
    // issues once tile k is done. Per issued, not yet retired tile: done?
    std::deque<bool> window_;
    uint64_t window_base_ = 0;
    std::vector<int> compute_parked_;
    void try_issue();
    bool head_blocked_ = false;
    struct Entry { AtJob* job; tlm::tlm_generic_payload* gp; };
    uint32_t fifo_depth_;
    sc_core::sc_time cycle_, last_issue_;
    bool have_issue_ = false;
    std::deque<Entry> fifo_;
    tlm::tlm_generic_payload* parked_ = nullptr;  // a tile waiting for FIFO space (END_REQ held back)
    std::vector<uint16_t> in_flight_;             // scoreboard: per depth tile
    std::vector<tlm::tlm_generic_payload*> ctx_gp_;
    std::vector<sc_core::sc_time> ctx_issue_;
    sc_core::sc_event issue_ev_, idle_ev_;
    AtPool<AtJob> jobs_;
    int trace_ = -1;
    int flush_ctx_ = -1;  // one context beyond tiles_in_flight replays the flush
    int busy_tiles_ = 0, tile_contexts_;
    tlm_utils::peq_with_cb_and_phase<AtDepthStage> in_peq_;  // BEGIN_REQs sent with a delay
    sc_core::sc_time last_done_;
    uint64_t tiles_ = 0, interlock_waits_ = 0, fifo_full_ = 0;
};

}  // namespace stochz
