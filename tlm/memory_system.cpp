#include "tlm/memory_system.h"

#include "tlm/at_bus.h"
#include "tlm/capture.h"
#include "tlm/memory.h"
#include "tlm/system.h"

namespace stochz {

using namespace sc_core;

namespace {

// Streams come from each transaction's StreamTag; an untagged one is depth.
MemoryMap untagged_map(uint64_t bytes) {
    MemoryMap m;
    m.hiz_base = m.tile_table_base = UINT64_MAX;
    m.end = bytes;
    return m;
}

}  // namespace

std::unique_ptr<Memory> make_memory(const Config& cfg, const MemoryMap& map) {
    const uint64_t bytes = map.end;
    if (cfg.memory.model == "fixed") return std::make_unique<Memory>("memory", bytes, sc_time(cfg.memory.latency_ns, SC_NS));
    DramTiming t = cfg.memory.model == "ddr4_2400"     ? DramTiming::DDR4_2400()
                   : cfg.memory.model == "lpddr4_3200" ? DramTiming::LPDDR4_3200()
                   : cfg.memory.model == "gddr6_16g"   ? DramTiming::GDDR6_16G()
                   : cfg.memory.model == "hbm2"        ? DramTiming::HBM2()
                                                       : DramTiming::HBM2_14_14_14();
    DramConfig d = DramConfig::from(t, cfg.memory.channels);
    d.request_bytes = cfg.memory.transaction_bytes;
    d.policy = cfg.memory.page_policy == "closed" ? DramPagePolicy::Closed : DramPagePolicy::Open;
    return std::make_unique<Memory>("memory", bytes, d, cfg.lt());
}

MemorySystem::MemorySystem(sc_module_name name, const Config& cfg, uint64_t bytes, Capture* capture)
    : sc_module(name), target("target"), at_(cfg.at()), memory_(make_memory(cfg, untagged_map(bytes))),
      to_store_("to_store") {
    const MemoryMap map = untagged_map(bytes);
    if (!at_) {
        bus_ = std::make_unique<MemoryBus>("bus", map, cfg.memory.transaction_bytes, cfg.memory.bytes_per_cycle,
                                           cfg.memory.clock_mhz, cfg.lt());
        target.bind(bus_->clients);  // hierarchical: each initiator keeps its own index at the bus
        bind_line(capture, "bus-memory", bus_->to_memory, memory_->target);
        if (cfg.lt() && memory_->dram()) {  // posted writes reach the DRAM model when the bus places them
            memory_->set_deferred_write_timing(true);
            bus_->set_write_timing([this, capture](uint64_t addr, const sc_time& at) {
                if (capture) return capture->write_timing(addr, at, [&] { memory_->write_timing(addr, at); });
                memory_->write_timing(addr, at);
            });
        }
        if (cfg.timing.debug_stall == "bus") bus_->debug_stall_after(64);
        bus_->check_order(cfg.timing.bus_order_check);
        return;
    }
    const sc_time slot = cycles((cfg.memory.transaction_bytes + cfg.memory.bytes_per_cycle - 1) / cfg.memory.bytes_per_cycle,
                                cfg.memory.clock_mhz);
    at_bus_ = std::make_unique<AtMemoryBus>("at_bus", map, slot, sc_time(cfg.memory.latency_ns, SC_NS), memory_->dram());
    at_bus_->set_shared_queue(cfg.memory.bus_queue_depth);
    if (cfg.timing.debug_stall == "bus") at_bus_->debug_stall_after(64);
    // The AT bus is timing only; the data of the initiators' functional-first
    // accesses comes by debug transport and lives in the memory's store.
    to_store_.bind(memory_->target);
    at_bus_->set_debug([this](tlm::tlm_generic_payload& gp) { return to_store_->transport_dbg(gp); });
    target.bind(at_bus_->clients);
}

MemorySystem::~MemorySystem() = default;

void MemorySystem::report(nlohmann::json& st) const {
    if (bus_) {
        bus_->report(st);
        // Each initiator reports its own traffic (the pipeline's memory port);
        // these are the bus's totals over all of them.
    } else {
        at_bus_->report(st);
    }
    memory_->report(st);
    if (at_bus_) {  // the data moved by debug transport: the accesses are the AT bus's
        st["memory.reads"] = at_bus_->reads();
        st["memory.writes"] = at_bus_->writes();
    }
}

uint64_t MemorySystem::activity() const {
    return (bus_ ? bus_->transactions() : at_bus_->granted()) + memory_->reads() + memory_->writes();
}

uint8_t* MemorySystem::data() { return memory_->data(); }
uint64_t MemorySystem::size() const { return memory_->size(); }

}  // namespace stochz
