#include "tlm/codec_unit.h"

#include <stdexcept>

namespace stochz {

CodecUnit::CodecUnit(sc_core::sc_module_name name, const Config::Codec& cfg)
    : sc_module(name), from_cache("from_cache"), to_memory("to_memory"), cfg_(cfg),
      codec_(make_codec(cfg.name)) {
    if (!codec_) throw std::logic_error("codec not implemented: " + cfg.name);  // config rejects it first
    from_cache.register_b_transport(this, &CodecUnit::b_transport);
    from_cache.register_transport_dbg(this, &CodecUnit::transport_dbg);
}

const char* CodecUnit::placement() const {
    return cfg_.name == "raw" ? "none" : cfg_.placement.c_str();
}

void CodecUnit::b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& delay) {
    ++lines_forwarded_;
    to_memory->b_transport(gp, delay);
}

unsigned int CodecUnit::transport_dbg(tlm::tlm_generic_payload& gp) { return to_memory->transport_dbg(gp); }

void CodecUnit::report(nlohmann::json& st) const {
    st["codec.name"] = cfg_.name;
    st["codec.placement"] = placement();
    st["codec.compress_calls"] = compress_calls_;
    st["codec.decompress_calls"] = decompress_calls_;
    st["codec.lines_forwarded"] = lines_forwarded_;
}

}  // namespace stochz
