// Memory bus and the memory behind it.
//
// MemoryBus: fixed-size transactions (64 B), `bytes_per_cycle` at `clock_mhz`;
// each transaction books its transfer slot on a SlotCalendar (order-
// independent under temporal decoupling), then the memory's latency applies
// to reads. Bytes are counted per stream (depth, HiZ, tile table): the
// transaction's StreamTag (tlm/port_extensions.h), else its address in the
// map. A Fence (an initiator's frame end) places the posted writes still
// waiting and answers with the end of that initiator's last slot.
// Memory: the backing store the depth buffer is finally read from, with
// either a fixed access latency or the DRAM model of rtl_models/dram_model.h
// (channels, banks, open rows, JEDEC-style timings, refresh; docs/DRAM.md):
// a read completes when its last data beat does; a write is posted but
// occupies its bank and the channel's data bus.
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/multi_passthrough_target_socket.h>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/dram_model.h"
#include "tlm/memory_map.h"
#include "tlm/timing.h"

namespace stochz {

// What a timed bus measures, shared by the LT MemoryBus and the AT bus
// (tlm/at_bus.h): per-stream latency histograms (arrival at the bus to
// completion) and bytes per stream per bin of simulated time (by transfer start).
struct BusTimingStats {
    // log2 buckets of nanoseconds: bucket b holds [2^(b-1), 2^b) ns (b = 0: < 1 ns).
    static constexpr int kLatencyBuckets = 24;
    std::array<std::array<std::array<uint64_t, kLatencyBuckets>, 2>, kStreams> latency_hist{};
    std::array<std::array<double, 2>, kStreams> latency_sum_ns{};
    sc_time series_bin = sc_time(1, sc_core::SC_US);
    std::array<std::vector<uint64_t>, kStreams> series;
    void transfer(Stream s, const sc_time& start, uint32_t bytes);
    void latency(Stream s, bool write, double ns);
    void report(nlohmann::json& stats) const;  // memory.latency.*, memory.series.*
};

class Memory : public sc_core::sc_module {
public:
    tlm_utils::simple_target_socket<Memory> target;

    Memory(sc_core::sc_module_name name, uint64_t bytes, sc_time latency);
    // With a DRAM timing model instead of the fixed latency (timed runs only).
    Memory(sc_core::sc_module_name name, uint64_t bytes, const DramConfig& dram, bool timed);
    const DramModel* dram() const { return dram_.get(); }
    DramModel* dram() { return dram_.get(); }  // timing.mode=at: the AT bus drives it
    // LT: a posted write's data lands at once (a later read must see it), its
    // DRAM bank and data-bus time when the bus places its slot (write_timing).
    void set_deferred_write_timing(bool on) { defer_writes_ = on; }
    void write_timing(uint64_t addr, const sc_time& at);
    void report(nlohmann::json& stats) const;
    uint8_t* data() { return store_.data(); }
    const uint8_t* data() const { return store_.data(); }
    uint64_t size() const { return store_.size(); }
    uint64_t reads() const { return reads_; }
    uint64_t writes() const { return writes_; }

private:
    void b_transport(tlm::tlm_generic_payload& gp, sc_time& delay);
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp);
    bool access(tlm::tlm_generic_payload& gp);
    std::vector<uint8_t> store_;
    sc_time latency_;
    std::unique_ptr<DramModel> dram_;
    bool timed_ = true;
    bool defer_writes_ = false;
    uint64_t reads_ = 0, writes_ = 0;
};

class MemoryBus : public sc_core::sc_module {
public:
    tlm_utils::multi_passthrough_target_socket<MemoryBus> clients;
    tlm_utils::simple_initiator_socket<MemoryBus> to_memory;

    MemoryBus(sc_core::sc_module_name name, const MemoryMap& map, uint32_t transaction_bytes,
              uint32_t bytes_per_cycle, double clock_mhz, bool timed);
    // Test hook (timing.debug_stall=bus): after `after` transactions the
    // request queue stops draining; the watchdog must stop the frame.
    void debug_stall_after(uint64_t after) { stall_after_ = after; }
    // Log every transaction's arrival and slot for memory.bus_order.* (timing.bus_order_check).
    void check_order(bool on) { check_order_ = on && timed_; }

    // The memory's timing of a posted write once its slot is placed (DRAM: Memory::write_timing).
    void set_write_timing(std::function<void(uint64_t addr, const sc_time& at)> f) { write_timing_ = std::move(f); }
    // Places every posted write still waiting; returns the end of the bus's last slot.
    sc_time finish();

    uint64_t bytes(Stream s, bool write) const { return bytes_[int(s)][write ? 1 : 0]; }
    uint64_t total_bytes() const;
    uint64_t transactions() const { return transactions_; }
    sc_time busy_time() const { return sc_time::from_value(calendar_.busy_value()); }
    sc_time wait_time() const { return sc_time::from_value(calendar_.waited_value()); }
    void report(nlohmann::json& stats) const;

private:
    void b_transport(int id, tlm::tlm_generic_payload& gp, sc_time& delay);
    unsigned int transport_dbg(int id, tlm::tlm_generic_payload& gp);
    // Books one transaction's slot at `arrival` and records it; returns the slot's start.
    sc_time place(uint64_t addr, Stream s, int id, bool write, const sc_time& arrival, const sc_time& horizon);
    // Posted writes wait (by arrival) until no read can come before them:
    // they are placed before any read that arrives at or after them, and once
    // the kernel's time has passed them. So under temporal decoupling a
    // write-back booked early in call order (a tile processed ahead) cannot
    // hold up a read that arrives before it, as it would in a calendar booked
    // in call order; they are served in arrival order, as on the AT bus.
    struct PendingWrite {
        uint64_t arrival, seq, addr;
        Stream stream;
        int id;  // the initiator (clients socket index)
        bool operator>(const PendingWrite& o) const { return arrival != o.arrival ? arrival > o.arrival : seq > o.seq; }
    };
    std::vector<PendingWrite> pending_;  // min-heap
    uint64_t pending_seq_ = 0;
    void place_writes(uint64_t upto, const sc_time& now);
    std::function<void(uint64_t, const sc_time&)> write_timing_;
    sc_time last_end_;
    std::vector<sc_time> last_end_of_;  // per initiator: the end of its last slot (a Fence's answer)
    MemoryMap map_;
    uint32_t transaction_bytes_;
    sc_time slot_;
    bool timed_;
    SlotCalendar calendar_;
    StreamBytes bytes_{};
    uint64_t transactions_ = 0;
    BusTimingStats timing_;
    int trace_ = -1;
    int act_queue_ = -1, act_busy_ = -1, act_bytes_[kStreams] = {-1, -1, -1};  // Activity signals
    uint64_t stall_after_ = UINT64_MAX;
    // (arrival, slot start) of every transaction in call order, kernel time
    // units: report() replays the arrivals through a time-ordered arbiter
    // (AtMemoryBus's rule: earliest arrival first) to measure how far the
    // call-order slot booking of temporal decoupling moves each slot.
    mutable std::vector<std::pair<uint64_t, uint64_t>> order_log_;  // sorted in place by report()
    bool check_order_ = false;
    sc_core::sc_event never_;
};

}  // namespace stochz
