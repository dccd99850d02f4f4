// A write-back cache as a TLM block: the depth cache, the HiZ cache and the
// tile-table cache are instances. Clients send 64-byte sector accesses
// (aligned generic payloads) on `target`; lines are `line_bytes` (64, 128 or
// 256); misses and evictions go out on `to_memory` as transactions of
// `transaction_bytes` (a line takes line_bytes / transaction_bytes of them).
//   read  hit: port slot + hit_cycles; miss: write back the LRU victim if
//         dirty, fetch the line, then hit_cycles.
//   write of a whole line (64-byte lines): allocates without fetching (the
//         writer owns the line, as after a fast clear or a full-line update);
//         with longer lines a write miss fetches the rest of the line.
// The port is booked by time slot (one access a cycle).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/cache_model.h"
#include "tlm/config.h"
#include "tlm/timing.h"

namespace stochz {

class CacheBlock : public sc_core::sc_module {
public:
    tlm_utils::simple_target_socket<CacheBlock> target;
    tlm_utils::simple_initiator_socket<CacheBlock> to_memory;

    CacheBlock(sc_core::sc_module_name name, const CacheConfig& cfg, double clock_mhz, bool timed,
               uint32_t transaction_bytes = 64);

    // Writes every dirty line back, starting at `at`; returns when the last
    // write was accepted. Lines stay valid (clean).
    sc_time flush(const sc_time& at);

    uint64_t hits() const { return hits_; }
    uint64_t misses() const { return misses_; }
    uint64_t evictions() const { return evictions_; }
    uint64_t writebacks() const { return writebacks_; }
    void report(nlohmann::json& stats, const std::string& prefix) const;
    const CacheModel& model() const { return model_; }
    // Debug access (no time, no replacement change): the cached copy or memory.
    unsigned int debug_access(tlm::tlm_generic_payload& gp) { return transport_dbg(gp); }

private:
    void b_transport(tlm::tlm_generic_payload& gp, sc_time& delay);
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp);
    // A whole line to or from memory at absolute time `at` (line_bytes /
    // transaction_bytes transactions); returns the last one's completion time.
    sc_time memory_access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at);

    CacheModel model_;
    sc_time hit_time_, port_slot_;
    bool timed_;
    SlotCalendar port_;
    uint32_t transaction_bytes_;
    std::vector<sc_time> ready_;
    int trace_ = -1;  // per slot: when its fill completes (a hit waits for it)
    uint64_t hits_ = 0, misses_ = 0, evictions_ = 0, writebacks_ = 0, hits_on_fill_ = 0;
    tlm::tlm_generic_payload mem_gp_;
};

}  // namespace stochz
