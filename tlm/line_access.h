// One 64-byte line access through an initiator socket at absolute time `at`,
// returning its completion time (the blocks that read and write whole lines:
// HiZ unit, depth unit). A failed access is a model bug, reported fatally.
#pragma once
#include <systemc>
#include <tlm>

#include "rtl_models/codec.h"

namespace stochz {

// A generic payload for one whole line or bus transaction of `bytes`
// (64 by default), no byte enables (timed or debug access).
inline void prepare_line(tlm::tlm_generic_payload& gp, tlm::tlm_command cmd, uint64_t addr, uint8_t* data,
                         uint32_t bytes = kLineBytes) {
    gp.set_command(cmd);
    gp.set_address(addr);
    gp.set_data_ptr(data);
    gp.set_data_length(bytes);
    gp.set_streaming_width(bytes);
    gp.set_byte_enable_ptr(nullptr);
    gp.set_dmi_allowed(false);
    gp.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
}

template <class Socket>
sc_core::sc_time line_access(Socket& port, tlm::tlm_generic_payload& gp, tlm::tlm_command cmd, uint64_t addr,
                             uint8_t* data, const sc_core::sc_time& at, bool timed, const char* who) {
    prepare_line(gp, cmd, addr, data);
    const sc_core::sc_time now = sc_core::sc_time_stamp();
    sc_core::sc_time d = timed ? at - now : sc_core::SC_ZERO_TIME;
    port->b_transport(gp, d);
    if (gp.is_response_error()) SC_REPORT_FATAL(who, ("line access failed: " + gp.get_response_string()).c_str());
    return now + d;
}

}  // namespace stochz
