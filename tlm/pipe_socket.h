// TLM-2.0 sockets for the pipeline's own payloads (triangles, tiles, HiZ
// feedback). Each link has its own protocol type, so a tile socket cannot be
// bound to a triangle socket by mistake. Transport is loosely timed and
// posted: the caller annotates the arrival time in `delay`; on return `delay`
// is the moment the target's input FIFO accepted the item (back-pressure).
#pragma once
#include <functional>

#include <systemc>
#include <tlm>

namespace stochz {

template <class T>
struct PipeProtocol {
    typedef T tlm_payload_type;
    typedef tlm::tlm_phase tlm_phase_type;
};

template <class T>
class PipeInitiatorSocket : public tlm::tlm_initiator_socket<32, PipeProtocol<T>>,
                            private tlm::tlm_bw_transport_if<PipeProtocol<T>> {
public:
    explicit PipeInitiatorSocket(const char* name) : tlm::tlm_initiator_socket<32, PipeProtocol<T>>(name) {
        this->bind(*static_cast<tlm::tlm_bw_transport_if<PipeProtocol<T>>*>(this));
    }
    void send(T& item, sc_core::sc_time& delay) { (*this)->b_transport(item, delay); }

private:
    tlm::tlm_sync_enum nb_transport_bw(T&, tlm::tlm_phase&, sc_core::sc_time&) override {
        return tlm::TLM_COMPLETED;
    }
    void invalidate_direct_mem_ptr(sc_dt::uint64, sc_dt::uint64) override {}
};

template <class T>
class PipeTargetSocket : public tlm::tlm_target_socket<32, PipeProtocol<T>>,
                         private tlm::tlm_fw_transport_if<PipeProtocol<T>> {
public:
    using Handler = std::function<void(T&, sc_core::sc_time&)>;
    explicit PipeTargetSocket(const char* name) : tlm::tlm_target_socket<32, PipeProtocol<T>>(name) {
        this->bind(*static_cast<tlm::tlm_fw_transport_if<PipeProtocol<T>>*>(this));
    }
    void on_receive(Handler h) { handler_ = std::move(h); }

private:
    void b_transport(T& item, sc_core::sc_time& delay) override { handler_(item, delay); }
    tlm::tlm_sync_enum nb_transport_fw(T& item, tlm::tlm_phase& phase, sc_core::sc_time& delay) override {
        handler_(item, delay);
        phase = tlm::END_RESP;
        return tlm::TLM_COMPLETED;
    }
    bool get_direct_mem_ptr(T&, tlm::tlm_dmi&) override { return false; }
    unsigned int transport_dbg(T&) override { return 0; }
    Handler handler_;
};

}  // namespace stochz
