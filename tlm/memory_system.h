// The built-in bus and memory as one public module (docs/LIBRARY.md): what
// the CLI binds a depth pipeline's memory port to, and what a user may bind
// one or several pipelines (or any other initiator) to.
//
//   target   multi_passthrough_target_socket: any number of initiators
//            timing.mode=functional, lt: b_transport -> MemoryBus (slot
//              calendar, bytes_per_cycle at memory.clock_mhz) -> Memory
//              (fixed memory.latency_ns or a DRAM preset: memory.model)
//            timing.mode=at: nb_transport_fw, the four phases -> AtMemoryBus
//              (arbitration between initiators, then fixed latency or the
//              DRAM model); TimingOnly transactions move no data
//            transport_dbg: the store, any length, no time
// Capacity: `bytes` from address 0. Untagged transactions (no StreamTag)
// count as depth traffic in the per-stream figures.
#pragma once
#include <memory>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/multi_passthrough_target_socket.h>
#include <tlm_utils/simple_initiator_socket.h>

#include "tlm/config.h"

namespace stochz {

class Memory;
class MemoryBus;
class AtMemoryBus;
class Capture;

class MemorySystem : public sc_core::sc_module {
public:
    tlm_utils::multi_passthrough_target_socket<MemorySystem> target;

    // cfg: memory.* (bus, latency, DRAM model), timing.mode, and the
    // timing.debug_stall / timing.bus_order_check test hooks. capture: the
    // CLI's --capture (tlm/capture.h): the bus-memory link through its tap.
    MemorySystem(sc_core::sc_module_name name, const Config& cfg, uint64_t bytes, Capture* capture = nullptr);
    ~MemorySystem() override;

    // memory.bus_busy_ns, .bus_wait_ns, .latency.*, .series.*, .bus_order.*,
    // memory.reads, .writes, .model, .dram.*: cumulative since the start.
    void report(nlohmann::json& flat) const;
    // Transactions the bus carried and memory accesses (any progress shows here).
    uint64_t activity() const;
    uint8_t* data();  // the store (address 0 = the first byte of target's range)
    uint64_t size() const;

private:
    bool at_;
    std::unique_ptr<Memory> memory_;
    std::unique_ptr<MemoryBus> bus_;
    std::unique_ptr<AtMemoryBus> at_bus_;
    tlm_utils::simple_initiator_socket_optional<MemorySystem> to_store_;  // AT: the AT bus's debug path to the store
};

}  // namespace stochz
