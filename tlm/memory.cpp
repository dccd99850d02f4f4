#include "tlm/memory.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "tlm/activity.h"
#include "tlm/at_job.h"
#include "tlm/port_extensions.h"
#include "tlm/record.h"
#include "tlm/trace.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;

Memory::Memory(sc_module_name name, uint64_t bytes, sc_time latency)
    : sc_module(name), target("target"), store_(bytes, 0), latency_(latency) {
    target.register_b_transport(this, &Memory::b_transport);
    target.register_transport_dbg(this, &Memory::transport_dbg);
}

Memory::Memory(sc_module_name name, uint64_t bytes, const DramConfig& dram, bool timed)
    : sc_module(name), target("target"), store_(bytes, 0), dram_(std::make_unique<DramModel>(dram)), timed_(timed) {
    target.register_b_transport(this, &Memory::b_transport);
    target.register_transport_dbg(this, &Memory::transport_dbg);
}

void Memory::report(nlohmann::json& st) const {
    st["memory.reads"] = reads_;
    st["memory.writes"] = writes_;
    st["memory.model"] = dram_ ? "dram" : "fixed";
    if (!dram_) return;
    DramStats d = dram_->stats();
    st["memory.dram.row_hits"] = d.row_hits;
    st["memory.dram.row_misses"] = d.row_misses;
    st["memory.dram.row_conflicts"] = d.row_conflicts;
    st["memory.dram.refresh_closures"] = d.refresh_closures;
    st["memory.dram.refreshes"] = d.refreshes;
    st["memory.dram.clamped_arrivals"] = d.clamped_arrivals;
    st["memory.dram.mean_latency_ns"] = (d.reads + d.writes) ? double(d.total_latency_ps) / double(d.reads + d.writes) / 1e3 : 0.0;
    st["memory.dram.peak_gb_per_s"] = dram_->peak_bytes_per_s() / 1e9;
}

bool Memory::access(tlm::tlm_generic_payload& gp) {
    uint64_t a = gp.get_address(), n = gp.get_data_length();
    if (a + n > store_.size() || a + n < a) {
        gp.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
        return false;
    }
    if (gp.get_byte_enable_ptr()) {
        gp.set_response_status(tlm::TLM_BYTE_ENABLE_ERROR_RESPONSE);
        return false;
    }
    if (gp.is_read()) std::memcpy(gp.get_data_ptr(), &store_[a], n);
    else if (gp.is_write()) std::memcpy(&store_[a], gp.get_data_ptr(), n);
    gp.set_response_status(tlm::TLM_OK_RESPONSE);
    return true;
}

void Memory::b_transport(tlm::tlm_generic_payload& gp, sc_time& delay) {
    if (!access(gp)) return;
    if (gp.is_read()) ++reads_;
    else ++writes_;
    if (dram_) {
        if (!timed_) return;
        if (gp.is_write() && defer_writes_) return;  // timed when the bus places its slot (write_timing)
        const sc_time now = sc_time_stamp();
        const uint64_t arrival_ps = uint64_t((now + delay).to_seconds() * 1e12 + 0.5);
        const uint64_t done_ps = dram_->access(gp.get_address(), gp.is_write(), arrival_ps);
        // A read returns when its data does; a write is posted (its bank and
        // bus time are booked inside the model).
        if (gp.is_read()) delay = sc_time(double(done_ps), sc_core::SC_PS) - now;
        return;
    }
    if (gp.is_read()) delay += latency_;  // writes are posted: the bus slot already carried the data
}

void Memory::write_timing(uint64_t addr, const sc_time& at) {
    if (!dram_ || !timed_) return;
    dram_->access(addr, true, uint64_t(at.to_seconds() * 1e12 + 0.5));
}

unsigned int Memory::transport_dbg(tlm::tlm_generic_payload& gp) {
    return access(gp) ? gp.get_data_length() : 0;
}

MemoryBus::MemoryBus(sc_module_name name, const MemoryMap& map, uint32_t transaction_bytes,
                     uint32_t bytes_per_cycle, double clock_mhz, bool timed)
    : sc_module(name), clients("clients"), to_memory("to_memory"), map_(map),
      transaction_bytes_(transaction_bytes),
      slot_(cycles((transaction_bytes + bytes_per_cycle - 1) / bytes_per_cycle, clock_mhz)),
      timed_(timed) {
    clients.register_b_transport(this, &MemoryBus::b_transport);
    clients.register_transport_dbg(this, &MemoryBus::transport_dbg);
    if (timed_ && TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    if (timed_ && Activity::active()) {
        Activity& a = *Activity::active();
        act_queue_ = a.signal("bus.queue", Activity::Kind::Level, "bus");
        act_busy_ = a.signal("bus.busy", Activity::Kind::Busy);
        for (int k = 0; k < kStreams; ++k)
            act_bytes_[k] = a.signal(std::string("bus.bytes_") + stream_name(Stream(k)), Activity::Kind::Counter);
    }
}

void MemoryBus::b_transport(int id, tlm::tlm_generic_payload& gp, sc_time& delay) {
    if (Fence* f = gp.get_extension<Fence>()) {
        // End of an initiator's frame: its posted writes still waiting take
        // their slots; the answer is when its last slot ends.
        place_writes(UINT64_MAX, sc_time_stamp());
        f->done = size_t(id) < last_end_of_.size() ? last_end_of_[size_t(id)] : SC_ZERO_TIME;
        f->answered = true;
        gp.set_response_status(tlm::TLM_OK_RESPONSE);
        return;
    }
    if (transactions_ >= stall_after_) {
        StallNote::set("bus (request queue never drains: timing.debug_stall=bus)");
        wait(never_);
    }
    if (gp.get_data_length() != transaction_bytes_ || gp.get_address() % transaction_bytes_) {
        gp.set_response_status(tlm::TLM_BURST_ERROR_RESPONSE);
        return;
    }
    const Stream s = stream_of(gp, map_);
    bytes_[int(s)][gp.is_write() ? 1 : 0] += transaction_bytes_;
    ++transactions_;
    const sc_time arrival = sc_time_stamp() + delay;
    if (!timed_) {
        to_memory->b_transport(gp, delay);
        delay = SC_ZERO_TIME;
        return;
    }
    const sc_time now = sc_time_stamp();
    place_writes(now.value(), now);  // no read can arrive before now
    if (gp.is_write()) {
        // Posted: the data lands now; the slot is placed in arrival order later.
        pending_.push_back({arrival.value(), pending_seq_++, gp.get_address(), s, id});
        std::push_heap(pending_.begin(), pending_.end(), std::greater<PendingWrite>());
        sc_time d = arrival + slot_ - now;
        to_memory->b_transport(gp, d);
        delay = arrival + slot_ - now;
        return;
    }
    place_writes(arrival.value(), now);  // writes that arrived first go first
    const sc_time start = place(gp.get_address(), s, id, false, arrival, now);
    delay = start + slot_ - now;
    to_memory->b_transport(gp, delay);
    timing_.latency(s, false, (sc_time_stamp() + delay - arrival).to_seconds() * 1e9);
    if (FrameRecorder* fr = FrameRecorder::active()) fr->bus(gp.get_address(), false, transaction_bytes_, arrival, start, now + delay);  // --record
}

void MemoryBus::place_writes(uint64_t upto, const sc_time& now) {
    while (!pending_.empty() && pending_.front().arrival <= upto) {
        std::pop_heap(pending_.begin(), pending_.end(), std::greater<PendingWrite>());
        const PendingWrite w = pending_.back();
        pending_.pop_back();
        const sc_time a = sc_time::from_value(w.arrival);
        // The calendar forgets intervals that end before the horizon: never
        // past now (a later read may arrive at now) nor past this write's
        // arrival (every interval it could overlap is still there).
        const sc_time start = place(w.addr, w.stream, w.id, true, a, a < now ? a : now);
        timing_.latency(w.stream, true, (start + slot_ - a).to_seconds() * 1e9);
        if (FrameRecorder* fr = FrameRecorder::active()) fr->bus(w.addr, true, transaction_bytes_, a, start, start + slot_);  // --record
        if (write_timing_) write_timing_(w.addr, start + slot_);
    }
}

sc_time MemoryBus::finish() {
    place_writes(UINT64_MAX, sc_time_stamp());
    return last_end_;
}

sc_time MemoryBus::place(uint64_t addr, Stream s, int id, bool write, const sc_time& arrival, const sc_time& horizon) {
    const sc_time start = calendar_.book(arrival, slot_, horizon);
    last_end_ = max_t(last_end_, start + slot_);
    if (last_end_of_.size() <= size_t(id)) last_end_of_.resize(size_t(id) + 1);
    last_end_of_[size_t(id)] = max_t(last_end_of_[size_t(id)], start + slot_);
    if (check_order_) order_log_.emplace_back(arrival.value(), start.value());
    timing_.transfer(s, start, transaction_bytes_);
    if (act_queue_ >= 0) {
        Activity& a = *Activity::active();
        a.interval(act_queue_, arrival, start);  // waiting for a bus slot
        a.interval(act_busy_, start, start + slot_);
        a.add(act_bytes_[int(s)], start + slot_, int32_t(transaction_bytes_));
    }
    if (trace_ >= 0) {
        static const char* names[kStreams][2] = {{"depth R", "depth W"}, {"hiz R", "hiz W"}, {"tile table R", "tile table W"}};
        TraceRecorder::active()->complete(trace_, names[int(s)][write ? 1 : 0], start, start + slot_, addr);
    }
    return start;
}

void BusTimingStats::transfer(Stream s, const sc_time& start, uint32_t bytes) {
    size_t bin = size_t(start.value() / series_bin.value());
    auto& ser = series[int(s)];
    if (bin >= ser.size()) ser.resize(bin + 1, 0);
    ser[bin] += bytes;
}

void BusTimingStats::latency(Stream s, bool write, double lat_ns) {
    // Bucket b >= 1 holds [2^(b-1), 2^b): the bit width of floor(lat) (the bounds are integers).
    const uint64_t f = lat_ns >= 1.0 ? uint64_t(lat_ns) : 0;
    const int b = std::min(kLatencyBuckets - 1, f ? 64 - __builtin_clzll(f) : 0);
    const int w = write ? 1 : 0;
    ++latency_hist[int(s)][w][b];
    latency_sum_ns[int(s)][w] += lat_ns;
}

void BusTimingStats::report(nlohmann::json& st) const {
    for (int k = 0; k < kStreams; ++k)
        for (int w = 0; w < 2; ++w) {
            std::string p = std::string("memory.latency.") + stream_name(Stream(k)) + (w ? "_write" : "_read");
            uint64_t n = 0;
            for (uint64_t c : latency_hist[k][w]) n += c;
            int last = kLatencyBuckets - 1;
            while (last > 0 && latency_hist[k][w][last] == 0) --last;
            st[p + ".count"] = n;
            st[p + ".mean_ns"] = n ? latency_sum_ns[k][w] / double(n) : 0.0;
            st[p + ".log2_ns_buckets"] = std::vector<uint64_t>(latency_hist[k][w].begin(), latency_hist[k][w].begin() + last + 1);
        }
    st["memory.series.bin_ns"] = series_bin.to_seconds() * 1e9;
    for (int k = 0; k < kStreams; ++k)
        st[std::string("memory.series.") + stream_name(Stream(k)) + "_bytes"] = series[k];
}

unsigned int MemoryBus::transport_dbg(int, tlm::tlm_generic_payload& gp) {
    return to_memory->transport_dbg(gp);
}

uint64_t MemoryBus::total_bytes() const {
    uint64_t t = 0;
    for (auto& s : bytes_) t += s[0] + s[1];
    return t;
}

void MemoryBus::report(nlohmann::json& st) const {
    report_stream_bytes(st, bytes_);
    st["memory.transactions"] = transactions_;
    st["memory.bus_busy_ns"] = busy_time().to_seconds() * 1e9;
    timing_.report(st);  // per-stream latency histograms (log2 ns buckets), bandwidth over simulated time
    st["memory.bus_wait_ns"] = wait_time().to_seconds() * 1e9;
    if (!check_order_) return;
    // Open-loop replay in arrival order (the responses do not feed back into
    // the pipeline, so this bounds the bus's own ordering error, not the frame's).
    // Counted in call order first, then sorted by arrival (ties by booked start:
    // equal-length slots make the order among ties irrelevant to the totals).
    uint64_t out_of_order = 0, max_arrival = 0;
    for (const auto& e : order_log_) {
        if (e.first < max_arrival) ++out_of_order;
        max_arrival = std::max(max_arrival, e.first);
    }
    std::sort(order_log_.begin(), order_log_.end());
    const uint64_t L = slot_.value();
    uint64_t free_at = 0, last_lt = 0, last_at = 0;
    double shift = 0, wait_lt = 0, wait_at = 0;
    for (const auto& e : order_log_) {
        const uint64_t start = std::max(free_at, e.first);
        free_at = start + L;
        shift += std::fabs(double(e.second) - double(start));
        wait_lt += double(e.second - e.first);
        wait_at += double(start - e.first);
        last_lt = std::max(last_lt, e.second + L);
        last_at = std::max(last_at, start + L);
    }
    const double ns = sc_core::sc_get_time_resolution().to_seconds() * 1e9, n = double(std::max<size_t>(1, order_log_.size()));
    st["memory.bus_order.out_of_order"] = out_of_order;  // arrived earlier than a transaction booked before it
    st["memory.bus_order.mean_slot_shift_ns"] = shift / n * ns;
    st["memory.bus_order.mean_wait_ns_booked"] = wait_lt / n * ns;
    st["memory.bus_order.mean_wait_ns_time_ordered"] = wait_at / n * ns;
    st["memory.bus_order.last_slot_end_ns_booked"] = double(last_lt) * ns;
    st["memory.bus_order.last_slot_end_ns_time_ordered"] = double(last_at) * ns;
}

}  // namespace stochz
