#include "tlm/at_bus.h"

#include <cstring>

#include "tlm/activity.h"
#include "tlm/port_extensions.h"
#include "tlm/trace.h"
#include "tlm/watchdog.h"

namespace stochz {

using namespace sc_core;

namespace {
// The bus's own note on a request: which initiator sent it, and when it arrived.
struct AtBusTag : tlm::tlm_extension<AtBusTag> {
    int id = 0;
    sc_time arrival;  // BEGIN_REQ (arbitration order)
    sc_time since;    // queued at its initiator (waits and latency)
    tlm::tlm_extension_base* clone() const override { return new AtBusTag(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { *this = static_cast<const AtBusTag&>(e); }
};
AtBusTag& tag(tlm::tlm_generic_payload& gp) {
    AtBusTag* t = gp.get_extension<AtBusTag>();
    if (!t) {
        t = new AtBusTag;
        gp.set_extension(t);
    }
    return *t;
}
}  // namespace

AtMemoryBus::AtMemoryBus(sc_module_name name, uint64_t bytes, sc_time slot, sc_time read_latency)
    : sc_module(name), clients("clients"), store_(bytes, 0), slot_(slot), latency_(read_latency),
      req_peq_(this, &AtMemoryBus::req_cb), resp_peq_(this, &AtMemoryBus::resp_cb) {
    clients.register_nb_transport_fw(this, &AtMemoryBus::nb_transport_fw);
    clients.register_transport_dbg(this, &AtMemoryBus::transport_dbg);
    SC_HAS_PROCESS(AtMemoryBus);
    SC_METHOD(grant);
    sensitive << grant_ev_;
    dont_initialize();
    SC_METHOD(slot_end);
    sensitive << slot_end_ev_;
    dont_initialize();
}

AtMemoryBus::AtMemoryBus(sc_module_name name, const MemoryMap& map, sc_time slot, sc_time read_latency,
                         DramModel* dram)
    : AtMemoryBus(name, 0, slot, read_latency) {
    timing_only_ = true;
    map_ = map;
    dram_ = dram;
    if (TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    if (Activity::active()) {
        Activity& a = *Activity::active();
        act_queue_ = a.signal("bus.queue", Activity::Kind::Level, "bus");
        act_busy_ = a.signal("bus.busy", Activity::Kind::Busy);
        for (int k = 0; k < kStreams; ++k)
            act_bytes_[k] = a.signal(std::string("bus.bytes_") + stream_name(Stream(k)), Activity::Kind::Counter);
    }
}

void AtMemoryBus::report(nlohmann::json& st) const {
    st["memory.bus_busy_ns"] = busy_.to_seconds() * 1e9;
    st["memory.bus_wait_ns"] = wait_.to_seconds() * 1e9;
    timing_.report(st);
}

tlm::tlm_sync_enum AtMemoryBus::nb_transport_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph,
                                                 sc_time& d) {
    if (ph == tlm::BEGIN_REQ) {
        AtBusTag& t = tag(gp);
        t.id = id;
        t.arrival = sc_time_stamp() + d;
        const AtQueuedSince* q = gp.get_extension<AtQueuedSince>();
        t.since = q && q->t < t.arrival ? q->t : t.arrival;
        req_peq_.notify(gp, ph, d);
        return tlm::TLM_ACCEPTED;
    }
    if (ph == tlm::END_RESP) {
        req_peq_.notify(gp, ph, d);
        return tlm::TLM_COMPLETED;
    }
    SC_REPORT_FATAL(name(), "unexpected phase on the forward path");
    return tlm::TLM_COMPLETED;
}

void AtMemoryBus::req_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase& ph) {
    if (ph == tlm::BEGIN_REQ) {
        const Req r{&gp, tag(gp).id, seq_++};
        if (queue_depth_ && waiting_.size() >= queue_depth_) {
            held_.push_back(r);  // the shared queue is full: END_REQ when it has room
            return;
        }
        waiting_.push_back(r);
        if (waiting_.size() > max_waiting_) max_waiting_ = waiting_.size();
        if (queue_depth_) {
            tlm::tlm_phase p = tlm::END_REQ;
            sc_time d = SC_ZERO_TIME;
            clients[r.id]->nb_transport_bw(gp, p, d);  // taken into the shared queue
        }
        // Arbitrate a delta later, once every request of this instant has arrived.
        grant_ev_.notify(SC_ZERO_TIME);
        return;
    }
    // END_RESP: that initiator's response channel is free again.
    const int id = tag(gp).id;
    resp_busy_[size_t(id)] = false;
    send_resp(id);
}

void AtMemoryBus::grant() {
    if (in_slot_ || waiting_.empty()) return;
    if (granted_ >= stall_after_) {
        StallNote::set("bus (the AT bus grants no more requests: timing.debug_stall=bus)");
        return;
    }
    // Earliest arrival; ties round-robin after the last initiator granted.
    // (A shared queue is a FIFO: its entries arrived in time order.)
    const int n = int(clients.size());
    size_t best = 0;
    for (size_t i = 1; !queue_depth_ && i < waiting_.size(); ++i) {
        const sc_time& ai = tag(*waiting_[i].gp).arrival;
        const sc_time& ab = tag(*waiting_[best].gp).arrival;
        if (ai < ab) { best = i; continue; }
        if (ai > ab) continue;
        auto rank = [&](int id) { return (id - last_id_ - 1 + 2 * n) % n; };
        if (rank(waiting_[i].id) < rank(waiting_[best].id)) best = i;
    }
    Req r = waiting_[best];
    waiting_.erase(waiting_.begin() + long(best));
    if (queue_depth_ && !held_.empty()) {  // room in the shared queue: the next held request enters
        const Req h = held_.front();
        held_.pop_front();
        waiting_.push_back(h);
        tlm::tlm_phase p = tlm::END_REQ;
        sc_time d = SC_ZERO_TIME;
        clients[h.id]->nb_transport_bw(*h.gp, p, d);
    }
    in_slot_ = r.gp;
    last_id_ = r.id;
    ++granted_;
    busy_ += slot_;
    tlm::tlm_generic_payload& gp = *r.gp;
    const uint64_t a = gp.get_address(), len = gp.get_data_length();
    const sc_time now = sc_time_stamp();
    wait_ += now - tag(*r.gp).since;
    ++(gp.is_write() ? writes_ : reads_);
    if (timing_only_) {
        const Stream s = stream_of(gp, map_);
        timing_.transfer(s, now, uint32_t(len));
        gp.set_response_status(tlm::TLM_OK_RESPONSE);
        if (act_queue_ >= 0) {
            Activity& act = *Activity::active();
            act.interval(act_queue_, tag(*r.gp).since, now);  // waiting for the grant
            act.interval(act_busy_, now, now + slot_);
            act.add(act_bytes_[int(s)], now + slot_, int32_t(len));
        }
        if (trace_ >= 0) {
            static const char* names[kStreams][2] = {{"depth R", "depth W"}, {"hiz R", "hiz W"}, {"tile table R", "tile table W"}};
            TraceRecorder::active()->complete(trace_, names[int(s)][gp.is_write() ? 1 : 0], now, now + slot_, a);
        }
    } else if (a + len > store_.size() || a + len < a) {
        gp.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    } else {
        if (gp.is_read()) std::memcpy(gp.get_data_ptr(), &store_[a], len);
        else std::memcpy(&store_[a], gp.get_data_ptr(), len);
        gp.set_response_status(tlm::TLM_OK_RESPONSE);
    }
    if (!queue_depth_) {  // per-initiator queues: END_REQ at the grant
        tlm::tlm_phase ph = tlm::END_REQ;
        sc_time d = SC_ZERO_TIME;
        clients[r.id]->nb_transport_bw(gp, ph, d);
    }
    slot_end_ev_.notify(slot_);
}

void AtMemoryBus::slot_end() {
    tlm::tlm_generic_payload* gp = in_slot_;
    in_slot_ = nullptr;
    const sc_time now = sc_time_stamp();
    last_end_ = now;
    sc_time lat = gp->is_read() ? latency_ : SC_ZERO_TIME;
    if (dram_) {
        // The DRAM model in simulated-time order: a read returns with its data,
        // a write is posted (its bank and data-bus time are booked in the model).
        const uint64_t now_ps = uint64_t(now.to_seconds() * 1e12 + 0.5);
        const uint64_t done_ps = dram_->access(gp->get_address(), gp->is_write(), now_ps);
        lat = gp->is_read() && done_ps > now_ps ? sc_time(double(done_ps - now_ps), SC_PS) : SC_ZERO_TIME;
    }
    if (timing_only_)
        timing_.latency(stream_of(*gp, map_), gp->is_write(), (now + lat - tag(*gp).since).to_seconds() * 1e9);
    resp_peq_.notify(*gp, tlm::BEGIN_RESP, lat);
    grant_ev_.notify(SC_ZERO_TIME);
}

unsigned int AtMemoryBus::transport_dbg(int, tlm::tlm_generic_payload& gp) {
    if (debug_) return debug_(gp);
    const uint64_t a = gp.get_address(), len = gp.get_data_length();
    if (timing_only_ || a + len > store_.size() || a + len < a) return 0;
    if (gp.is_read()) std::memcpy(gp.get_data_ptr(), &store_[a], len);
    else if (gp.is_write()) std::memcpy(&store_[a], gp.get_data_ptr(), len);
    return unsigned(len);
}

void AtMemoryBus::resp_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase&) {
    const int id = tag(gp).id;
    if (resp_q_.size() <= size_t(id)) {
        resp_q_.resize(size_t(id) + 1);
        resp_busy_.resize(size_t(id) + 1, false);
    }
    resp_q_[size_t(id)].push_back(&gp);
    send_resp(id);
}

void AtMemoryBus::send_resp(int id) {
    auto& q = resp_q_[size_t(id)];
    while (!resp_busy_[size_t(id)] && !q.empty()) {
        tlm::tlm_generic_payload* gp = q.front();
        q.pop_front();
        tlm::tlm_phase ph = tlm::BEGIN_RESP;
        sc_time d = SC_ZERO_TIME;
        tlm::tlm_sync_enum s = clients[id]->nb_transport_bw(*gp, ph, d);
        if (s == tlm::TLM_ACCEPTED) resp_busy_[size_t(id)] = true;  // until END_RESP
        // TLM_COMPLETED, or TLM_UPDATED with END_RESP: the channel is free at once.
    }
}

AtBridge::AtBridge(sc_module_name name) : sc_module(name), target("target"), initiator("initiator") {
    target.register_b_transport(this, &AtBridge::b_transport);
    initiator.register_nb_transport_bw(this, &AtBridge::nb_transport_bw);
}

void AtBridge::b_transport(tlm::tlm_generic_payload& gp, sc_time& delay) {
    // No temporal decoupling on the AT side: first reach the annotated time.
    if (delay > SC_ZERO_TIME) wait(delay);
    delay = SC_ZERO_TIME;
    tlm::tlm_phase ph = tlm::BEGIN_REQ;
    sc_time d = SC_ZERO_TIME;
    tlm::tlm_sync_enum s = initiator->nb_transport_fw(gp, ph, d);
    if (s == tlm::TLM_COMPLETED) {
        if (d > SC_ZERO_TIME) wait(d);
        return;
    }
    if (s != tlm::TLM_ACCEPTED) SC_REPORT_FATAL(name(), "unsupported return path from the AT target");
    wait(begin_resp_);  // END_REQ comes first; the transaction is over at BEGIN_RESP
}

tlm::tlm_sync_enum AtBridge::nb_transport_bw(tlm::tlm_generic_payload&, tlm::tlm_phase& ph, sc_time& d) {
    if (ph == tlm::END_REQ) {
        end_req_.notify(d);
        return tlm::TLM_ACCEPTED;
    }
    if (ph == tlm::BEGIN_RESP) {
        begin_resp_.notify(d);
        return tlm::TLM_COMPLETED;  // END_RESP implied
    }
    SC_REPORT_FATAL(name(), "unexpected phase on the backward path");
    return tlm::TLM_COMPLETED;
}

}  // namespace stochz
