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
//
// For the compressed depth cache (tlm/codec_unit.h): several clients may bind
// `target` (the depth unit and the pre-cache codec; the depth unit and the
// post-cache codec on the tile-table cache); with whole_line_memory a miss or
// eviction is one transaction of the whole line (a post-cache codec takes a
// whole tile); an eviction hook may take a dirty victim over (hybrid codec);
// peek() and drop() look at and discard lines without traffic.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/multi_passthrough_target_socket.h>

#include "rtl_models/cache_model.h"
#include "tlm/at_job.h"
#include "tlm/config.h"
#include "tlm/timing.h"

namespace stochz {

class CacheBlock : public sc_core::sc_module {
public:
    tlm_utils::multi_passthrough_target_socket<CacheBlock> target;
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
    unsigned int debug_access(tlm::tlm_generic_payload& gp) { return transport_dbg(0, gp); }

    // A miss or eviction moves the whole line as one transaction (post-cache codec).
    void set_whole_line_memory(bool on) { whole_line_memory_ = on; }
    // Called for a dirty victim (eviction or flush) before its write-back, with
    // the line's data and the time it leaves; returns true if it wrote the
    // line elsewhere itself (then no write-back), with `done` its completion.
    using EvictHook = std::function<bool(uint64_t addr, const uint8_t* data, const sc_time& at, sc_time& done)>;
    void set_evict_hook(EvictHook h) { evict_hook_ = std::move(h); }
    // Told of every capacity eviction (a dirty victim written back or taken by
    // the hook, or a clean victim dropped) with the victim line's address and
    // the time it leaves; it only observes (HiZ feedback on eviction). Not
    // called by flush() or drop(): the line leaves at the frame's end or is
    // discarded by its owner, no victim of replacement.
    using EvictListener = std::function<void(uint64_t line_addr, uint32_t line_bytes, const sc_time& at)>;
    void set_evict_listener(EvictListener l) { evict_listener_ = std::move(l); }
    // The 64-byte sector at addr if cached (no time, no replacement change).
    bool peek(uint64_t addr, uint8_t* sector) const;
    // Discards the line holding addr without writing it back (its data is dead).
    void drop(uint64_t addr);
    // A whole line straight to the next level at `at` (for an eviction hook).
    sc_time write_to_memory(uint64_t addr, uint8_t* data, const sc_time& at) {
        return memory_access(tlm::TLM_WRITE_COMMAND, addr, data, at);
    }
    uint64_t dropped() const { return dropped_; }
    // Told of every drop() call before it acts (the capture tap of the codec's drops, tlm/capture.h).
    void set_drop_observer(std::function<void(uint64_t addr)> f) { drop_observer_ = std::move(f); }
    // timing.mode=at: record each access (and flushed line) for the AT cache `id` (tlm/at_job.h).
    void set_at_id(AtCacheId id) { at_id_ = id; }

private:
    void b_transport(int id, tlm::tlm_generic_payload& gp, sc_time& delay);
    unsigned int transport_dbg(int id, tlm::tlm_generic_payload& gp);
    // Writes back a dirty victim (or hands it to the hook); returns the completion time.
    sc_time write_back(uint64_t addr, uint8_t* data, const sc_time& at);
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
    uint64_t hits_ = 0, misses_ = 0, evictions_ = 0, writebacks_ = 0, hits_on_fill_ = 0, dropped_ = 0,
             hooked_ = 0;
    bool whole_line_memory_ = false;
    EvictHook evict_hook_;
    EvictListener evict_listener_;
    std::function<void(uint64_t)> drop_observer_;
    tlm::tlm_generic_payload mem_gp_;
    AtCacheId at_id_ = AtCacheId::None;
    AtRecorder* recorder() const { return at_id_ == AtCacheId::None ? nullptr : AtRecorder::active(); }
};

}  // namespace stochz
