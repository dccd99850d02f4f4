// The codec slot between the depth cache and the memory bus (post-cache
// placement). With the RAW codec it forwards every line unchanged and adds no
// time: RAW lines are read and written individually, only where touched.
// Compressing codecs (issue 4) work on whole tiles here on eviction, and in
// the pre-cache slot between the depth unit and the cache; both take their
// compress/decompress time on a booked port.
#pragma once
#include <memory>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/codec.h"
#include "tlm/config.h"

namespace stochz {

class CodecUnit : public sc_core::sc_module {
public:
    tlm_utils::simple_target_socket<CodecUnit> from_cache;
    tlm_utils::simple_initiator_socket<CodecUnit> to_memory;

    CodecUnit(sc_core::sc_module_name name, const Config::Codec& cfg);
    TileCodec& codec() { return *codec_; }
    // "none" for RAW: nothing is compressed anywhere.
    const char* placement() const;
    void report(nlohmann::json& stats) const;

private:
    void b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& delay);
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp);
    Config::Codec cfg_;
    std::unique_ptr<TileCodec> codec_;
    uint64_t compress_calls_ = 0, decompress_calls_ = 0, lines_forwarded_ = 0;
};

}  // namespace stochz
