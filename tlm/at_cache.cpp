#include "tlm/at_cache.h"

#include <memory>

#include "tlm/at_bus.h"
#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

namespace {
DECLARE_EXTENDED_PHASE(AT_MISS_START);  // a granted miss sends its bus transactions

// The cache's own tag on a payload: which in-flight access it belongs to.
struct AtCacheTag : tlm::tlm_extension<AtCacheTag> {
    uint32_t op = 0;
    tlm::tlm_extension_base* clone() const override { return new AtCacheTag(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { op = static_cast<const AtCacheTag&>(e).op; }
};

uint32_t& tag_of(tlm::tlm_generic_payload& gp) {
    AtCacheTag* t = gp.get_extension<AtCacheTag>();
    if (!t) {
        t = new AtCacheTag;
        gp.set_extension(t);
    }
    return t->op;
}
}  // namespace

AtCache::AtCache(sc_module_name name, size_t frames, uint32_t hit_cycles, double clock_mhz, uint32_t transaction_bytes)
    : sc_module(name), target("target"), to_bus("to_bus"), cycle_(cycles(1, clock_mhz)),
      hit_time_(cycles(hit_cycles, clock_mhz)), transaction_bytes_(transaction_bytes), ready_(frames),
      waiters_(frames), fill_count_(frames, 0), req_peq_(this, &AtCache::req_cb),
      evt_peq_(this, &AtCache::evt_cb) {
    target.register_nb_transport_fw(this, &AtCache::nb_transport_fw);
    to_bus.register_nb_transport_bw(this, &AtCache::nb_transport_bw);
    if (TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
}

tlm::tlm_sync_enum AtCache::nb_transport_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
    if (ph != tlm::BEGIN_REQ) {
        if (ph == tlm::END_RESP) return tlm::TLM_COMPLETED;
        SC_REPORT_FATAL(name(), "unexpected phase on the forward path");
    }
    if (d > SC_ZERO_TIME) {  // arrives later: the PEQ holds it until then
        tag_of(gp) = uint32_t(id);
        req_peq_.notify(gp, ph, d);
        return tlm::TLM_ACCEPTED;
    }
    d = accept(id, gp);
    ph = tlm::END_REQ;
    return tlm::TLM_UPDATED;
}

void AtCache::req_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase&) {
    const int id = int(tag_of(gp));
    sc_time d = accept(id, gp);
    tlm::tlm_phase ph = tlm::END_REQ;
    target[id]->nb_transport_bw(gp, ph, d);
}

sc_time AtCache::accept(int id, tlm::tlm_generic_payload& gp) {
    const AtOpExtension* ext = gp.get_extension<AtOpExtension>();
    if (!ext || !ext->item) SC_REPORT_FATAL(name(), "an AT cache access without its recorded item");
    uint32_t op;
    if (free_ops_.empty()) {
        op = uint32_t(ops_.size());
        ops_.emplace_back();
    } else {
        op = free_ops_.back();
        free_ops_.pop_back();
    }
    Op& o = ops_[op];
    o.gp = &gp;
    o.id = id;
    o.item = ext->item;
    o.job = ext->job;
    o.reads_left = 0;
    tag_of(gp) = op;
    ++accesses_;
    ++in_flight_;
    const sc_time now = sc_time_stamp();
    const sc_time start = max_t(now, port_free_);
    port_free_ = start + cycle_;
    o.start = start;
    port_wait_ += start - now;
    const uint32_t f = o.item->slot;
    if (o.item->hit) {
        if (fill_count_[f]) {  // the frame's fill is in flight: wait for it
            ++fill_merges_;
            waiters_[f].push_back(op);
        } else {
            respond(op, max_t(start, ready_[f]) + hit_time_);
        }
    } else {
        ++misses_;
        for (uint32_t i = o.item->txn_begin; i < o.item->txn_end; ++i) o.reads_left += !o.job->txns[i].write;
        if (o.reads_left) ++fill_count_[f];
        if (start > now) evt_peq_.notify(gp, AT_MISS_START, start - now);
        else start_miss(op);
    }
    return start - now;
}

void AtCache::start_miss(uint32_t op) {
    Op& o = ops_[op];
    for (uint32_t i = o.item->txn_begin; i < o.item->txn_end; ++i) bus_q_.push_back(bus_payload(op, o.job->txns[i]));
    send_bus();
    if (!o.reads_left) {
        // A whole-line write allocates without a fill.
        ready_[o.item->slot] = max_t(ready_[o.item->slot], sc_time_stamp());
        respond(op, sc_time_stamp() + hit_time_);
    }
}

void AtCache::fill_done(uint32_t op) {
    Op& o = ops_[op];
    const sc_time t = sc_time_stamp() + o.item->extra;
    const uint32_t f = o.item->slot;
    fill_time_ += t - o.start;
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, o.item->write ? "write miss" : "read miss", o.start, t, o.job->tile);
    ready_[f] = max_t(ready_[f], t);
    respond(op, t + hit_time_);
    if (--fill_count_[f] == 0) {
        for (uint32_t w : waiters_[f]) respond(w, max_t(ops_[w].start, t) + hit_time_);
        waiters_[f].clear();
    }
}

void AtCache::respond(uint32_t op, const sc_time& at) {
    const sc_time now = sc_time_stamp();
    evt_peq_.notify(*ops_[op].gp, tlm::BEGIN_RESP, at > now ? at - now : SC_ZERO_TIME);
}

void AtCache::evt_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph) {
    const uint32_t op = tag_of(gp);
    if (ph == AT_MISS_START) {
        start_miss(op);
        return;
    }
    // BEGIN_RESP: the access is done.
    Op& o = ops_[op];
    tlm::tlm_phase p = tlm::BEGIN_RESP;
    sc_time d = SC_ZERO_TIME;
    const int id = o.id;
    o.gp = nullptr;
    free_ops_.push_back(op);
    --in_flight_;
    target[id]->nb_transport_bw(gp, p, d);  // runners complete on BEGIN_RESP (END_RESP implied)
}

tlm::tlm_generic_payload* AtCache::bus_payload(uint32_t op, const AtBusTxn& t) {
    tlm::tlm_generic_payload* gp = bus_payloads_.take();
    gp->set_command(t.write ? tlm::TLM_WRITE_COMMAND : tlm::TLM_READ_COMMAND);
    gp->set_address(t.addr);
    gp->set_data_ptr(nullptr);  // data moved functionally (tlm/at_job.h)
    gp->set_data_length(transaction_bytes_);
    gp->set_streaming_width(transaction_bytes_);
    gp->set_byte_enable_ptr(nullptr);
    gp->set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    tag_of(*gp) = op;
    AtQueuedSince* q = gp->get_extension<AtQueuedSince>();
    if (!q) {
        q = new AtQueuedSince;
        gp->set_extension(q);
    }
    q->t = sc_time_stamp();
    return gp;
}

void AtCache::send_bus() {
    while (!bus_req_out_ && !bus_q_.empty()) {
        tlm::tlm_generic_payload* gp = bus_q_.front();
        bus_q_.pop_front();
        tlm::tlm_phase ph = tlm::BEGIN_REQ;
        sc_time d = SC_ZERO_TIME;
        bus_req_out_ = true;
        tlm::tlm_sync_enum s = to_bus->nb_transport_fw(*gp, ph, d);
        if (s == tlm::TLM_UPDATED && ph == tlm::END_REQ && d == SC_ZERO_TIME) bus_req_out_ = false;
        else if (s != tlm::TLM_ACCEPTED) SC_REPORT_FATAL(name(), "unsupported bus return path");
    }
}

tlm::tlm_sync_enum AtCache::nb_transport_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time&) {
    if (ph == tlm::END_REQ) {
        bus_req_out_ = false;
        send_bus();
        return tlm::TLM_ACCEPTED;
    }
    if (ph != tlm::BEGIN_RESP) SC_REPORT_FATAL(name(), "unexpected phase from the bus");
    const uint32_t op = tag_of(gp);
    const bool read = gp.is_read();
    bus_payloads_.give(&gp);
    if (read && --ops_[op].reads_left == 0) fill_done(op);
    return tlm::TLM_COMPLETED;
}

}  // namespace stochz
