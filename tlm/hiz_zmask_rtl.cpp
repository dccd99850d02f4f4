#include "tlm/hiz_zmask_rtl.h"

#include "Vzmask_hiz.h"
#include "tlm/hiz_zmask_rtl_impl.h"

namespace stochz {

sc_dt::sc_bv<128> to_bv(const ZMaskSamples& m) {
    sc_dt::sc_bv<128> b;
    for (int w = 0; w < 4; ++w) {
        uint32_t x = 0;
        for (int i = 0; i < 32; ++i) x |= uint32_t(m[size_t(w * 32 + i)]) << i;
        b.set_word(w, x);
    }
    return b;
}

ZMaskSamples from_bv(const sc_dt::sc_bv<128>& b) {
    ZMaskSamples m;
    for (int w = 0; w < 4; ++w) {
        const uint32_t x = b.get_word(w);
        for (int i = 0; i < 32; ++i)
            if ((x >> i) & 1u) m.set(size_t(w * 32 + i));
    }
    return m;
}

template class ZmaskRtlAdapter<Vzmask_hiz>;

std::unique_ptr<ZMaskCore> attach_rtl_zmask_core(HizUnit& hiz, const Config& cfg) {
    auto core = std::make_unique<ZmaskRtlAdapter<Vzmask_hiz>>("zmask_rtl", cfg.timing.clock_mhz);
    hiz.attach_zmask_core(core.get());
    return core;
}

}  // namespace stochz
