#include "tlm/cache_block.h"

#include <cstring>
#include <stdexcept>

#include "tlm/line_access.h"
#include "tlm/trace.h"

#include "rtl_models/codec.h"

namespace stochz {

using namespace sc_core;

CacheBlock::CacheBlock(sc_module_name name, const CacheConfig& cfg, double clock_mhz, bool timed,
                       uint32_t transaction_bytes)
    : sc_module(name), target("target"), to_memory("to_memory"),
      model_(uint64_t(cfg.size_kb) * 1024, cfg.line_bytes, cfg.ways, cfg.set_index == "xor"),
      hit_time_(cycles(cfg.hit_cycles, clock_mhz)), port_slot_(cycles(1, clock_mhz)), timed_(timed),
      transaction_bytes_(transaction_bytes) {
    if (cfg.line_bytes % transaction_bytes || cfg.line_bytes < kLineBytes)
        throw std::invalid_argument("cache line not a multiple of the bus transaction");
    ready_.assign(size_t(model_.sets()) * model_.ways(), SC_ZERO_TIME);
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    target.register_b_transport(this, &CacheBlock::b_transport);
    target.register_transport_dbg(this, &CacheBlock::transport_dbg);
}

sc_time CacheBlock::memory_access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, const sc_time& at) {
    const sc_time now = sc_time_stamp();
    sc_time done = at;
    const uint32_t step = whole_line_memory_ ? model_.line_bytes() : transaction_bytes_;
    for (uint32_t off = 0; off < model_.line_bytes(); off += step) {
        prepare_line(mem_gp_, cmd, addr + off, data + off, step);
        sc_time d = timed_ ? at - now : SC_ZERO_TIME;
        to_memory->b_transport(mem_gp_, d);
        if (mem_gp_.is_response_error())
            SC_REPORT_FATAL(name(), ("memory error: " + mem_gp_.get_response_string()).c_str());
        done = max_t(done, now + d);
    }
    return timed_ ? done : now;
}

sc_time CacheBlock::write_back(uint64_t addr, uint8_t* data, const sc_time& at) {
    sc_time done;
    if (evict_hook_ && evict_hook_(addr, data, at, done)) {
        ++hooked_;
        return done;
    }
    ++writebacks_;
    return memory_access(tlm::TLM_WRITE_COMMAND, addr, data, at);
}

bool CacheBlock::peek(uint64_t addr, uint8_t* sector) const {
    CacheModel::Slot slot;
    if (!model_.find(addr, slot)) return false;
    std::memcpy(sector, const_cast<CacheModel&>(model_).data(slot) + (addr - model_.line_addr(addr)), kLineBytes);
    return true;
}

void CacheBlock::drop(uint64_t addr) {
    if (drop_observer_) drop_observer_(addr);  // capture / replay tap (tlm/capture.h)
    CacheModel::Slot slot;
    if (!model_.find(addr, slot)) return;
    model_.invalidate(slot);
    ++dropped_;
}

void CacheBlock::b_transport(int, tlm::tlm_generic_payload& gp, sc_time& delay) {
    const uint64_t addr = gp.get_address();
    if (gp.get_data_length() != kLineBytes || addr % kLineBytes || gp.get_byte_enable_ptr()) {
        gp.set_response_status(tlm::TLM_BURST_ERROR_RESPONSE);
        return;
    }
    const sc_time now = sc_time_stamp();
    sc_time t = now + delay;
    if (timed_) t = port_.book(t, port_slot_, now);
    AtRecorder* rec = recorder();
    if (rec) rec->cache_begin(at_id_, gp.is_write());
    CacheModel::Slot slot;
    const bool hit = model_.lookup(addr, slot);
    if (hit) {
        ++hits_;
        const sc_time ready = ready_[model_.slot_index(slot)];
        if (timed_ && ready > t) {  // the line's fill is still in flight: wait for it (an MSHR merge)
            ++hits_on_fill_;
            t = ready;
        }
    } else {
        ++misses_;
        const sc_time miss_start = t;
        CacheModel::Victim v;
        slot = model_.victim_slot(addr, v);
        sc_time wb_done = t;
        if (v.valid) {
            ++evictions_;
            // Posted write-back; the fill waits only for the bus slot ordering.
            if (v.dirty) wb_done = write_back(v.addr, model_.data(slot), t);
            if (evict_listener_) evict_listener_(v.addr, model_.line_bytes(), t);
        }
        // A read needs the line; so does a write that covers only part of it.
        if (gp.is_read() || model_.line_bytes() > kLineBytes)
            t = memory_access(tlm::TLM_READ_COMMAND, model_.line_addr(addr), model_.data(slot), t);
        (void)wb_done;
        model_.fill(slot, addr, false);
        ready_[model_.slot_index(slot)] = t;
        if (trace_ >= 0) TraceRecorder::active()->complete(trace_, gp.is_read() ? "read miss" : "write miss", miss_start, t, addr);
    }
    uint8_t* sector = model_.data(slot) + (addr - model_.line_addr(addr));
    if (gp.is_read()) {
        std::memcpy(gp.get_data_ptr(), sector, kLineBytes);
    } else {
        std::memcpy(sector, gp.get_data_ptr(), kLineBytes);
        model_.mark_dirty(slot);
    }
    gp.set_response_status(tlm::TLM_OK_RESPONSE);
    if (rec) rec->cache_end(hit, uint32_t(model_.slot_index(slot)));
    delay = timed_ ? t + hit_time_ - now : SC_ZERO_TIME;
}

unsigned int CacheBlock::transport_dbg(int, tlm::tlm_generic_payload& gp) {
    // Debug accesses see and update the cached copy when there is one, and
    // never change the replacement state.
    CacheModel::Slot slot;
    uint64_t a = gp.get_address();
    if (gp.get_data_length() == kLineBytes && !(a % kLineBytes) && model_.find(a, slot)) {
        uint8_t* sector = model_.data(slot) + (a - model_.line_addr(a));
        if (gp.is_read()) std::memcpy(gp.get_data_ptr(), sector, kLineBytes);
        else if (gp.is_write()) std::memcpy(sector, gp.get_data_ptr(), kLineBytes);
        if (gp.is_write()) to_memory->transport_dbg(gp);  // keep memory in step (write-through for debug)
        return kLineBytes;
    }
    return to_memory->transport_dbg(gp);
}

sc_time CacheBlock::flush(const sc_time& at) {
    sc_time last = at;
    sc_time t = at;
    AtRecorder* rec = recorder();
    model_.for_each_dirty([&](uint64_t addr, uint8_t* data) {
        if (rec) rec->cache_begin(at_id_, true);
        sc_time done = write_back(addr, data, t);
        if (rec) rec->cache_end(false, 0);
        if (timed_) t += port_slot_;
        last = max_t(last, done);
    });
    return last;
}

void CacheBlock::report(nlohmann::json& st, const std::string& p) const {
    st[p + ".hits"] = hits_;
    st[p + ".misses"] = misses_;
    st[p + ".evictions"] = evictions_;
    st[p + ".writebacks"] = writebacks_;
    st[p + ".hits_waiting_for_fill"] = hits_on_fill_;
    if (evict_hook_) st[p + ".evictions_taken_by_codec"] = hooked_;
    if (dropped_) st[p + ".lines_dropped"] = dropped_;
}

}  // namespace stochz
