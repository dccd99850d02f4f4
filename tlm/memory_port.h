// The depth pipeline's memory port: where its caches (and a post-cache
// codec) meet the one TLM-2.0 initiator socket the user binds to their
// interconnect or memory (docs/LIBRARY.md).
//
//   lines     (target, many clients) the caches' line traffic and debug
//             accesses, in the pipeline's own addresses [0, footprint)
//   at_lines  (target, many clients; timing.mode=at) the AT caches' timed
//             bus transactions, four phases
//   out       (initiator) to the user's memory, at base + the pipeline address
//
// Per mode:
//   functional, lt  every line transaction goes out by b_transport with its
//                   data (the target holds the pipeline's buffers); the LT
//                   delay is the target's
//   at              the data moves by debug transport, in program order
//                   (functional first, docs/TIMING.md), and each bus
//                   transaction is then replayed in simulated time through the
//                   four phases on a payload of the port's own (memory manager,
//                   StreamTag, TimingOnly, AtQueuedSince; no data to copy).
//                   The request exclusion rule holds at the socket: one
//                   BEGIN_REQ out until its END_REQ (or BEGIN_RESP); the AT
//                   caches' requests wait here, the oldest first, ties between
//                   caches round robin (memory.bus_queue_depth = 0) or in
//                   arrival order (> 0), as the bus would arbitrate them.
// Debug transport is translated to base + address and passed on.
// Bytes and transactions are counted per stream (memory.bytes.*,
// memory.transactions: the pipeline's own traffic).
#pragma once
#include <array>
#include <deque>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/multi_passthrough_target_socket.h>
#include <tlm_utils/peq_with_cb_and_phase.h>
#include <tlm_utils/simple_initiator_socket.h>

#include "tlm/memory_map.h"
#include "tlm/port_extensions.h"

namespace stochz {

class MemoryPort : public sc_core::sc_module, private tlm::tlm_mm_interface {
public:
    enum class Mode { Functional, Lt, At };
    using LineSocket = tlm_utils::multi_passthrough_target_socket<MemoryPort, 32, tlm::tlm_base_protocol_types, 0,
                                                                  sc_core::SC_ZERO_OR_MORE_BOUND>;
    LineSocket lines;
    LineSocket at_lines;  // bound in timing.mode=at only
    tlm_utils::simple_initiator_socket<MemoryPort> out;

    // fifo_ties: same-instant AT requests in arrival order instead of round robin.
    MemoryPort(sc_core::sc_module_name name, const MemoryMap& map, uint64_t base, Mode mode, uint32_t transaction_bytes,
               bool fifo_ties);
    ~MemoryPort() override;

    uint64_t base() const { return base_; }
    // Debug transport of [addr, addr + n) in the pipeline's addresses (read-back,
    // fast clear), marked OutOfFrame.
    void debug_read(uint64_t addr, uint8_t* data, uint64_t n);
    void debug_write(uint64_t addr, const uint8_t* data, uint64_t n);
    // LT frame end: when is everything sent done? A Fence; false if the target does not answer.
    bool fence(const sc_core::sc_time& at, sc_core::sc_time& done);
    // AT: nothing waiting here and no transaction out.
    bool at_idle() const { return out_count_ == 0 && waiting_ == 0; }

    uint64_t transactions() const { return transactions_; }
    uint64_t responses() const { return responses_; }  // AT: timed transactions completed
    uint64_t bytes(Stream s, bool write) const { return bytes_[int(s)][write ? 1 : 0]; }
    void report(nlohmann::json& stats) const;  // memory.bytes.*, memory.transactions

private:
    void b_transport(int id, tlm::tlm_generic_payload& gp, sc_core::sc_time& delay);
    unsigned int transport_dbg(int id, tlm::tlm_generic_payload& gp);
    unsigned int debug(tlm::tlm_generic_payload& gp);  // translated, restored
    tlm::tlm_sync_enum at_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    tlm::tlm_sync_enum out_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_core::sc_time& d);
    void out_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph);  // delayed END_REQ / BEGIN_RESP
    void pick();
    void end_req(tlm::tlm_generic_payload& out);
    void begin_resp(tlm::tlm_generic_payload& out);
    void free(tlm::tlm_generic_payload* gp) override;  // tlm_mm_interface: back to the pool

    // One of the port's own payloads and the AT cache request it stands for.
    struct Out {
        tlm::tlm_generic_payload gp;
        std::vector<uint8_t> scratch;  // a target that copies anyway copies into this
        tlm::tlm_generic_payload* in = nullptr;
        int id = 0;
        bool end_req_seen = false;
        bool needs_end_resp = false;  // the target expects END_RESP on the forward path
    };
    Out& out_of(tlm::tlm_generic_payload& gp);
    struct Waiting { tlm::tlm_generic_payload* gp = nullptr; sc_core::sc_time arrival; uint64_t seq = 0; };

    MemoryMap map_;
    uint64_t base_;
    Mode mode_;
    uint32_t transaction_bytes_;
    bool fifo_ties_;
    std::array<StreamTag, kStreams> tags_;
    OutOfFrame out_of_frame_;
    tlm::tlm_generic_payload fence_gp_, dbg_gp_;
    // AT
    std::vector<std::unique_ptr<Out>> outs_;
    std::vector<Out*> free_outs_;
    std::vector<Waiting> waiting_by_id_;  // at most one request per AT cache (it waits for END_REQ)
    size_t waiting_ = 0;
    uint64_t seq_ = 0;
    int last_id_ = -1;
    Out* req_out_ = nullptr;   // the BEGIN_REQ awaiting END_REQ
    size_t out_count_ = 0;     // sent, not yet responded
    sc_core::sc_event pick_ev_;
    tlm_utils::peq_with_cb_and_phase<MemoryPort> out_peq_;
    StreamBytes bytes_{};
    uint64_t transactions_ = 0, responses_ = 0;
};

}  // namespace stochz
