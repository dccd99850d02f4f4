// Approximately-timed memory bus and memory: the bus of timing.mode=at
// (tlm/at_job.h), and a self-contained bus + memory for its testbench.
//
// Base protocol, four phases, no temporal decoupling:
//   BEGIN_REQ  (initiator -> bus, may carry a delay): enters the request PEQ
//              at now + delay, then waits in the arbiter
//   END_REQ    (bus -> initiator) when the bus grants the data slot: the port
//              takes a new request only when it is free (back-pressure: an
//              initiator may not send its next BEGIN_REQ before END_REQ)
//   BEGIN_RESP (bus -> initiator) at the slot's end for a write (posted), at
//              slot end + the memory's read latency for a read; one response
//              in flight per initiator, later ones wait for END_RESP
//   END_RESP   (initiator -> bus), or TLM_COMPLETED on BEGIN_RESP
// Arbitration: the earliest request in simulated time; ties between
// initiators round-robin after the last one granted. Data moves at the
// grant, so memory contents follow grant order. In the pipeline the bus is
// timing only (no store: the functional memory holds the data) and the read
// latency is fixed or the DRAM model's, asked at the slot's end in simulated
// time order (so the DRAM sees requests in arrival order).
#pragma once
#include <deque>
#include <functional>
#include <unordered_map>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/multi_passthrough_target_socket.h>
#include <tlm_utils/peq_with_cb_and_phase.h>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/dram_model.h"
#include "tlm/memory.h"
#include "tlm/memory_map.h"
#include "tlm/timing.h"

namespace stochz {

// Set by an initiator that queues requests for the bus itself (AtCache): when
// the request entered that queue. The bus's waits and latency histograms
// count from then, as the LT bus counts from a miss's arrival, so the two
// modes' memory.latency.* and memory.bus_wait_ns compare.
struct AtQueuedSince : tlm::tlm_extension<AtQueuedSince> {
    sc_core::sc_time t;
    tlm::tlm_extension_base* clone() const override { return new AtQueuedSince(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { t = static_cast<const AtQueuedSince&>(e).t; }
};

class AtMemoryBus : public sc_core::sc_module {
public:
    tlm_utils::multi_passthrough_target_socket<AtMemoryBus> clients;

    // slot: one transaction's data transfer; read_latency: the memory's, after the slot.
    AtMemoryBus(sc_core::sc_module_name name, uint64_t bytes, sc_time slot, sc_time read_latency);
    // Pipeline bus (timing only): streams by StreamTag or else `map`, latency fixed or from `dram` (may be null).
    AtMemoryBus(sc_core::sc_module_name name, const MemoryMap& map, sc_time slot, sc_time read_latency,
                DramModel* dram);
    // memory.bus_busy_ns, memory.bus_wait_ns, memory.latency.*, memory.series.*
    void report(nlohmann::json& stats) const;
    sc_time last_slot_end() const { return last_end_; }
    // memory.bus_queue_depth: 0 = per-initiator queues (END_REQ at the grant,
    // arbitration between the initiators' heads); N = one shared FIFO of N
    // requests (END_REQ when a request enters it, served in arrival order).
    void set_shared_queue(uint32_t depth) { queue_depth_ = depth; }
    // Test hook (timing.debug_stall=bus in AT): after `after` grants the bus grants no more.
    void debug_stall_after(uint64_t after) { stall_after_ = after; }
    bool idle() const { return !in_slot_ && waiting_.empty() && held_.empty(); }

    // Debug transport (the data of a pipeline's functional-first accesses):
    // to `f` (the memory that holds the data) instead of the bus's own store.
    void set_debug(std::function<unsigned int(tlm::tlm_generic_payload&)> f) { debug_ = std::move(f); }

    uint8_t* data() { return store_.data(); }
    uint64_t granted() const { return granted_; }
    uint64_t reads() const { return reads_; }    // granted reads and writes
    uint64_t writes() const { return writes_; }
    sc_time busy_time() const { return busy_; }
    size_t max_waiting() const { return max_waiting_; }

private:
    struct Req { tlm::tlm_generic_payload* gp; int id; uint64_t seq; };
    tlm::tlm_sync_enum nb_transport_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d);
    unsigned int transport_dbg(int id, tlm::tlm_generic_payload& gp);
    std::function<unsigned int(tlm::tlm_generic_payload&)> debug_;
    uint64_t reads_ = 0, writes_ = 0;
    void req_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);
    void resp_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);
    void grant();
    void slot_end();
    void send_resp(int id);

    std::vector<uint8_t> store_;
    bool timing_only_ = false;
    MemoryMap map_{};
    DramModel* dram_ = nullptr;
    BusTimingStats timing_;
    sc_time wait_, last_end_;
    // Observability (pipeline bus): trace track and activity signals, as the LT bus's.
    int trace_ = -1, act_queue_ = -1, act_busy_ = -1, act_bytes_[kStreams] = {-1, -1, -1};
    sc_time slot_, latency_;
    tlm_utils::peq_with_cb_and_phase<AtMemoryBus> req_peq_, resp_peq_;
    sc_core::sc_event grant_ev_;
    std::deque<Req> waiting_;  // in PEQ (time) order
    uint32_t queue_depth_ = 0;
    uint64_t stall_after_ = UINT64_MAX;
    std::deque<Req> held_;     // shared queue full: waiting to enter it (END_REQ held back)
    tlm::tlm_generic_payload* in_slot_ = nullptr;
    sc_core::sc_event slot_end_ev_;
    int last_id_ = -1;
    uint64_t seq_ = 0, granted_ = 0;
    size_t max_waiting_ = 0;
    sc_time busy_;
    // Per initiator: responses ready to send, and whether one awaits END_RESP.
    std::vector<std::deque<tlm::tlm_generic_payload*>> resp_q_;
    std::vector<bool> resp_busy_;
};

// LT -> AT bridge: b_transport on `target` becomes the four-phase exchange on
// `initiator` (wait until the annotated time, BEGIN_REQ, wait for BEGIN_RESP,
// END_RESP). The caller blocks for the whole transaction.
class AtBridge : public sc_core::sc_module {
public:
    tlm_utils::simple_target_socket<AtBridge> target;
    tlm_utils::simple_initiator_socket<AtBridge> initiator;
    explicit AtBridge(sc_core::sc_module_name name);

private:
    void b_transport(tlm::tlm_generic_payload& gp, sc_time& delay);
    tlm::tlm_sync_enum nb_transport_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d);
    sc_core::sc_event end_req_, begin_resp_;
};

}  // namespace stochz
