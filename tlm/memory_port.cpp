#include "tlm/memory_port.h"

#include <stdexcept>
#include <string>

#include "tlm/at_bus.h"
#include "tlm/at_job.h"

namespace stochz {

using namespace sc_core;

namespace {
// The port's own payloads know which Out they belong to.
struct OutTag : tlm::tlm_extension<OutTag> {
    void* out = nullptr;
    tlm::tlm_extension_base* clone() const override { return new OutTag(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { out = static_cast<const OutTag&>(e).out; }
};
}  // namespace

MemoryPort::MemoryPort(sc_module_name name, const MemoryMap& map, uint64_t base, Mode mode, uint32_t transaction_bytes,
                       bool fifo_ties)
    : sc_module(name), lines("lines"), at_lines("at_lines"), out("out"), map_(map), base_(base), mode_(mode),
      transaction_bytes_(transaction_bytes), fifo_ties_(fifo_ties), out_peq_(this, &MemoryPort::out_cb) {
    for (int s = 0; s < kStreams; ++s) tags_[size_t(s)].stream = Stream(s);
    dbg_gp_.set_extension(&out_of_frame_);  // the fast clear and the read-back
    lines.register_b_transport(this, &MemoryPort::b_transport);
    lines.register_transport_dbg(this, &MemoryPort::transport_dbg);
    at_lines.register_nb_transport_fw(this, &MemoryPort::at_fw);
    out.register_nb_transport_bw(this, &MemoryPort::out_bw);
    SC_HAS_PROCESS(MemoryPort);
    SC_METHOD(pick);
    sensitive << pick_ev_;
    dont_initialize();
}

MemoryPort::~MemoryPort() { dbg_gp_.clear_extension(&out_of_frame_); }

void MemoryPort::b_transport(int, tlm::tlm_generic_payload& gp, sc_time& delay) {
    const uint64_t a = gp.get_address();
    const Stream s = map_.stream_of(a);
    bytes_[int(s)][gp.is_write() ? 1 : 0] += gp.get_data_length();
    ++transactions_;
    if (mode_ == Mode::At) {
        // Functional first: the data moves now, the timing is replayed later (at_lines).
        if (AtRecorder* rec = AtRecorder::active()) rec->bus(a, gp.is_write());
        const unsigned int n = debug(gp);
        gp.set_response_status(n == gp.get_data_length() ? tlm::TLM_OK_RESPONSE : tlm::TLM_ADDRESS_ERROR_RESPONSE);
        delay = SC_ZERO_TIME;
        return;
    }
    gp.set_address(base_ + a);
    StreamTag* before = gp.set_extension(&tags_[size_t(s)]);
    out->b_transport(gp, delay);
    gp.set_extension(before);  // the caller's payload as it was (ours is never owned by it)
    gp.set_address(a);
}

unsigned int MemoryPort::transport_dbg(int, tlm::tlm_generic_payload& gp) { return debug(gp); }

unsigned int MemoryPort::debug(tlm::tlm_generic_payload& gp) {
    const uint64_t a = gp.get_address();
    gp.set_address(base_ + a);
    const unsigned int n = out->transport_dbg(gp);
    gp.set_address(a);
    return n;
}

void MemoryPort::debug_read(uint64_t addr, uint8_t* data, uint64_t n) {
    for (uint64_t off = 0; off < n; off += 4096) {
        const uint32_t len = uint32_t(std::min<uint64_t>(4096, n - off));
        dbg_gp_.set_command(tlm::TLM_READ_COMMAND);
        dbg_gp_.set_address(base_ + addr + off);
        dbg_gp_.set_data_ptr(data + off);
        dbg_gp_.set_data_length(len);
        dbg_gp_.set_streaming_width(len);
        dbg_gp_.set_byte_enable_ptr(nullptr);
        if (out->transport_dbg(dbg_gp_) != len)
            throw std::runtime_error(std::string(name()) + ": the memory behind the port answered a debug read of " +
                                     std::to_string(len) + " bytes at " + std::to_string(base_ + addr + off) +
                                     " short (it must hold [base, base + footprint); docs/LIBRARY.md)");
    }
}

void MemoryPort::debug_write(uint64_t addr, const uint8_t* data, uint64_t n) {
    for (uint64_t off = 0; off < n; off += 4096) {
        const uint32_t len = uint32_t(std::min<uint64_t>(4096, n - off));
        dbg_gp_.set_command(tlm::TLM_WRITE_COMMAND);
        dbg_gp_.set_address(base_ + addr + off);
        dbg_gp_.set_data_ptr(const_cast<uint8_t*>(data + off));
        dbg_gp_.set_data_length(len);
        dbg_gp_.set_streaming_width(len);
        dbg_gp_.set_byte_enable_ptr(nullptr);
        if (out->transport_dbg(dbg_gp_) != len)
            throw std::runtime_error(std::string(name()) + ": the memory behind the port answered a debug write of " +
                                     std::to_string(len) + " bytes at " + std::to_string(base_ + addr + off) +
                                     " short (it must hold [base, base + footprint); docs/LIBRARY.md)");
    }
}

bool MemoryPort::fence(const sc_time& at, sc_time& done) {
    if (mode_ != Mode::Lt) return false;
    static uint8_t none = 0;
    fence_gp_.set_command(tlm::TLM_IGNORE_COMMAND);
    fence_gp_.set_address(base_);
    fence_gp_.set_data_ptr(&none);
    fence_gp_.set_data_length(0);  // a target that ignores the Fence copies nothing
    fence_gp_.set_streaming_width(0);
    fence_gp_.set_byte_enable_ptr(nullptr);
    fence_gp_.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    Fence f;
    fence_gp_.set_extension(&f);
    const sc_time now = sc_time_stamp();
    sc_time d = at > now ? at - now : SC_ZERO_TIME;
    out->b_transport(fence_gp_, d);
    fence_gp_.clear_extension(&f);
    done = f.done;
    return f.answered;
}

// ---- AT: the caches' timed transactions, one BEGIN_REQ out at a time ----

MemoryPort::Out& MemoryPort::out_of(tlm::tlm_generic_payload& gp) {
    OutTag* t = gp.get_extension<OutTag>();
    if (!t) SC_REPORT_FATAL(name(), "a response for a payload the port did not send");
    return *static_cast<Out*>(t->out);
}

tlm::tlm_sync_enum MemoryPort::at_fw(int id, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
    if (ph == tlm::END_RESP) return tlm::TLM_COMPLETED;
    if (ph != tlm::BEGIN_REQ) SC_REPORT_FATAL(name(), "unexpected phase from an AT cache");
    if (waiting_by_id_.size() <= size_t(id)) waiting_by_id_.resize(size_t(id) + 1);
    Waiting& w = waiting_by_id_[size_t(id)];
    if (w.gp) SC_REPORT_FATAL(name(), "an AT cache sent a BEGIN_REQ before its END_REQ");
    w = {&gp, sc_time_stamp() + d, seq_++};
    ++waiting_;
    // Arbitrate a delta later, once every request of this instant has arrived.
    pick_ev_.notify(d);
    return tlm::TLM_ACCEPTED;
}

void MemoryPort::pick() {
    if (req_out_ || !waiting_) return;
    const sc_time now = sc_time_stamp();
    const int n = int(waiting_by_id_.size());
    int best = -1;
    auto rank = [&](int id) { return (id - last_id_ - 1 + 2 * n) % n; };
    for (int i = 0; i < n; ++i) {
        const Waiting& w = waiting_by_id_[size_t(i)];
        if (!w.gp || w.arrival > now) continue;
        if (best < 0) { best = i; continue; }
        const Waiting& b = waiting_by_id_[size_t(best)];
        if (w.arrival != b.arrival) { if (w.arrival < b.arrival) best = i; continue; }
        if (fifo_ties_ ? w.seq < b.seq : rank(i) < rank(best)) best = i;
    }
    if (best < 0) return;  // the earliest is still to come (its own notification wakes us)
    Waiting w = waiting_by_id_[size_t(best)];
    waiting_by_id_[size_t(best)] = Waiting{};
    --waiting_;
    last_id_ = best;
    Out* o;
    if (free_outs_.empty()) {
        outs_.push_back(std::make_unique<Out>());
        o = outs_.back().get();
        o->gp.set_mm(this);
        o->scratch.assign(transaction_bytes_, 0);
        OutTag* t = new OutTag;
        t->out = o;
        o->gp.set_extension(t);
        o->gp.set_extension(new StreamTag);
        o->gp.set_extension(new TimingOnly);
        o->gp.set_extension(new AtQueuedSince);
    } else {
        o = free_outs_.back();
        free_outs_.pop_back();
    }
    tlm::tlm_generic_payload& in = *w.gp;
    tlm::tlm_generic_payload& g = o->gp;
    const uint32_t len = in.get_data_length();
    if (o->scratch.size() < len) o->scratch.assign(len, 0);
    g.set_command(in.get_command());
    g.set_address(base_ + in.get_address());
    g.set_data_ptr(o->scratch.data());
    g.set_data_length(len);
    g.set_streaming_width(len);
    g.set_byte_enable_ptr(nullptr);
    g.set_dmi_allowed(false);
    g.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    g.get_extension<StreamTag>()->stream = map_.stream_of(in.get_address());
    const AtQueuedSince* q = in.get_extension<AtQueuedSince>();
    g.get_extension<AtQueuedSince>()->t = q ? q->t : w.arrival;
    o->in = &in;
    o->id = best;
    o->end_req_seen = false;
    o->needs_end_resp = false;
    req_out_ = o;
    ++out_count_;
    g.acquire();
    tlm::tlm_phase ph = tlm::BEGIN_REQ;
    sc_time d = SC_ZERO_TIME;
    const tlm::tlm_sync_enum s = out->nb_transport_fw(g, ph, d);
    if (s == tlm::TLM_ACCEPTED) return;
    if (s == tlm::TLM_UPDATED && ph == tlm::END_REQ) {
        if (d == SC_ZERO_TIME) end_req(g);
        else out_peq_.notify(g, tlm::END_REQ, d);
        return;
    }
    if (s == tlm::TLM_UPDATED && ph == tlm::BEGIN_RESP) o->needs_end_resp = true;
    else if (s != tlm::TLM_COMPLETED) SC_REPORT_FATAL(name(), "unsupported return path from the memory");
    out_peq_.notify(g, tlm::BEGIN_RESP, d);  // the response (END_REQ implied)
}

void MemoryPort::end_req(tlm::tlm_generic_payload& g) {
    Out& o = out_of(g);
    if (o.end_req_seen) return;
    o.end_req_seen = true;
    if (req_out_ == &o) req_out_ = nullptr;
    tlm::tlm_phase p = tlm::END_REQ;
    sc_time d = SC_ZERO_TIME;
    at_lines[o.id]->nb_transport_bw(*o.in, p, d);  // the cache may send its next request now
    if (waiting_) pick_ev_.notify(SC_ZERO_TIME);
}

void MemoryPort::begin_resp(tlm::tlm_generic_payload& g) {
    Out& o = out_of(g);
    if (!o.end_req_seen) end_req(g);
    tlm::tlm_phase p = tlm::BEGIN_RESP;
    sc_time d = SC_ZERO_TIME;
    tlm::tlm_generic_payload* in = o.in;
    o.in = nullptr;
    in->set_response_status(g.get_response_status());
    at_lines[o.id]->nb_transport_bw(*in, p, d);  // the AT caches complete on BEGIN_RESP
    --out_count_;
    ++responses_;
}

tlm::tlm_sync_enum MemoryPort::out_bw(tlm::tlm_generic_payload& g, tlm::tlm_phase& ph, sc_time& d) {
    if (ph == tlm::END_REQ) {
        if (d == SC_ZERO_TIME) end_req(g);
        else out_peq_.notify(g, tlm::END_REQ, d);
        return tlm::TLM_ACCEPTED;
    }
    if (ph != tlm::BEGIN_RESP) SC_REPORT_FATAL(name(), "unexpected phase from the memory");
    if (d > SC_ZERO_TIME) {
        out_of(g).needs_end_resp = true;
        out_peq_.notify(g, tlm::BEGIN_RESP, d);
        return tlm::TLM_ACCEPTED;
    }
    begin_resp(g);
    g.release();
    return tlm::TLM_COMPLETED;  // END_RESP implied
}

void MemoryPort::out_cb(tlm::tlm_generic_payload& g, const tlm::tlm_phase& ph) {
    if (ph == tlm::END_REQ) {
        end_req(g);
        return;
    }
    const bool end_resp = out_of(g).needs_end_resp;
    begin_resp(g);
    if (end_resp) {
        tlm::tlm_phase p = tlm::END_RESP;
        sc_time d = SC_ZERO_TIME;
        out->nb_transport_fw(g, p, d);
    }
    g.release();
}

void MemoryPort::free(tlm::tlm_generic_payload* gp) {
    gp->reset();  // auto extensions a target may have left
    free_outs_.push_back(&out_of(*gp));
}

void MemoryPort::report(nlohmann::json& st) const {
    report_stream_bytes(st, bytes_);
    st["memory.transactions"] = transactions_;
}

}  // namespace stochz
