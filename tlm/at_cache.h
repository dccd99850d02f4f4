// AT cache port (timing.mode=at): the timing of the depth, HiZ and
// tile-table caches. The functional CacheBlock already decided each access's
// outcome in program order (tlm/at_job.h); this block decides when it happens.
//
//   BEGIN_REQ  (job runner -> cache) one access; the payload carries an
//              AtOpExtension naming the recorded AtItem and its job
//   END_REQ    (cache -> runner) when the port takes it: one access a cycle,
//              in arrival order (back-pressure: a runner sends its next
//              access on this socket only after END_REQ)
//   BEGIN_RESP (cache -> runner) hit: port slot + hit_cycles, later if the
//              line frame is still being filled (an MSHR merge); miss: the
//              victim write-back (posted) and the fill go to the bus at the
//              port slot, and the response follows the fill's last read
//              (+ hit_cycles, + a post-cache decompressor's time)
//   END_RESP   implied: runners return TLM_COMPLETED on BEGIN_RESP
// Bus side: an AtMemoryBus initiator, one BEGIN_REQ outstanding until its
// END_REQ, requests queued in the order the port granted them.
#pragma once
#include <deque>
#include <memory>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/multi_passthrough_target_socket.h>
#include <tlm_utils/peq_with_cb_and_phase.h>
#include <tlm_utils/simple_initiator_socket.h>

#include "tlm/at_job.h"
#include "tlm/timing.h"

namespace stochz {

// Names the recorded access a payload stands for.
struct AtOpExtension : tlm::tlm_extension<AtOpExtension> {
    const AtItem* item = nullptr;
    const AtJob* job = nullptr;
    uint32_t tag = 0;  // the initiator's own bookkeeping
    tlm::tlm_extension_base* clone() const override { return new AtOpExtension(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { *this = static_cast<const AtOpExtension&>(e); }
};

class AtCache : public sc_core::sc_module {
public:
    tlm_utils::multi_passthrough_target_socket<AtCache> target;
    tlm_utils::simple_initiator_socket<AtCache> to_bus;

    // frames: sets x ways of the functional cache (slot indices in AtItem::slot).
    AtCache(sc_core::sc_module_name name, size_t frames, uint32_t hit_cycles, double clock_mhz,
            uint32_t transaction_bytes);

    uint64_t accesses() const { return accesses_; }
    sc_core::sc_time port_wait() const { return port_wait_; }  // sum of arrival -> port slot
    uint64_t fill_merges() const { return fill_merges_; }       // hits that waited for a frame's fill
    sc_core::sc_time fill_time() const { return fill_time_; }  // sum of miss start -> fill done
    uint64_t misses() const { return misses_; }
    bool idle() const { return in_flight_ == 0 && bus_q_.empty() && !bus_req_out_; }

private:
    struct Op {
        tlm::tlm_generic_payload* gp = nullptr;
        int id = 0;
        const AtItem* item = nullptr;
        const AtJob* job = nullptr;
        sc_core::sc_time start;
        uint32_t reads_left = 0;
        bool free = true;
    };
    tlm::tlm_sync_enum nb_transport_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    tlm::tlm_sync_enum nb_transport_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void req_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);
    void evt_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);
    // Port slot for an access that arrived now; returns END_REQ's delay.
    sc_core::sc_time accept(int id, tlm::tlm_generic_payload& gp);
    void start_miss(uint32_t op);
    void fill_done(uint32_t op);
    void respond(uint32_t op, const sc_core::sc_time& at);
    void send_bus();
    tlm::tlm_generic_payload* bus_payload(uint32_t op, const AtBusTxn& t);

    sc_core::sc_time cycle_, hit_time_;
    uint32_t transaction_bytes_;
    sc_core::sc_time port_free_;
    std::vector<sc_core::sc_time> ready_;   // per frame: when its last fill completes
    std::vector<std::vector<uint32_t>> waiters_;  // per frame being filled: hits waiting (op ids)
    std::vector<uint32_t> fill_count_;       // per frame: fills in flight
    std::vector<Op> ops_;
    std::vector<uint32_t> free_ops_;
    tlm_utils::peq_with_cb_and_phase<AtCache> req_peq_, evt_peq_;
    // Bus transactions: payload pool, queue, the one awaiting END_REQ.
    AtPool<tlm::tlm_generic_payload> bus_payloads_;
    std::deque<tlm::tlm_generic_payload*> bus_q_;
    bool bus_req_out_ = false;
    uint64_t accesses_ = 0, misses_ = 0, fill_merges_ = 0;
    sc_core::sc_time port_wait_, fill_time_;
    uint64_t in_flight_ = 0;
    int trace_ = -1;
};

}  // namespace stochz
