// The RTL ZMASK core (rtl/zmask_hiz.sv, Verilated with --sc into the
// sc_module Vzmask_hiz) behind the HiZ unit's ZMaskCore interface
// (hiz.core=rtl; docs/VERIFICATION.md). The adapter is a thin pin-level
// driver: it puts one operation on the RTL's input ports, raises in_valid,
// clocks the RTL until out_valid, and reads the result; the number of clock
// cycles the RTL's own handshake took becomes the operation's time (x the
// pipeline clock). The clock is a signal the adapter toggles in delta cycles
// (wait(SC_ZERO_TIME)) so simulated time does not move inside the HiZ unit's
// loosely-timed call: it needs a thread context (the front end's in LT and
// functional, a replay's driver, a testbench's thread).
#pragma once
#include <memory>

#include <systemc>

#include "tlm/config.h"
#include "tlm/hiz_unit.h"

namespace stochz {

template <class V>
class ZmaskRtlAdapter : public sc_core::sc_module, public ZMaskCore {
public:
    ZmaskRtlAdapter(sc_core::sc_module_name name, double clock_mhz);
    sc_core::sc_time run(CompareFunc f, bool depth_write, bool full_cover_update, const ZMaskEntry& e,
                         const ZMaskSamples& covered, uint32_t lo, uint32_t hi, CoarseDecision& decision,
                         ZMaskEntry& updated) override;
    uint64_t operations() const { return ops_; }
    uint64_t total_cycles() const { return cycles_; }
    uint64_t last_cycles() const { return last_; }

private:
    void edge(bool level);
    V rtl_;
    sc_core::sc_signal<bool> clk_, rst_n_, in_valid_, in_ready_, in_depth_write_, in_full_cover_, in_dir_, out_valid_, out_dir_;
    sc_core::sc_signal<uint32_t> in_func_, in_n_samples_, in_n_layers_, in_single_, in_layer_[4], in_lo_, in_hi_;
    sc_core::sc_signal<uint32_t> out_decision_, out_single_, out_layer_[4];
    sc_core::sc_signal<sc_dt::sc_bv<128>> in_sel0_, in_sel1_, in_covered_, out_sel0_, out_sel1_;
    sc_core::sc_time period_;
    bool reset_done_ = false;
    uint64_t ops_ = 0, cycles_ = 0, last_ = 0;
};

class HizUnit;
// The RTL core attached to `hiz` (kept alive by the caller).
std::unique_ptr<ZMaskCore> attach_rtl_zmask_core(HizUnit& hiz, const Config& cfg);

// Conversions between the C++ entry's bitsets and the RTL's 128-bit ports.
sc_dt::sc_bv<128> to_bv(const ZMaskSamples& m);
ZMaskSamples from_bv(const sc_dt::sc_bv<128>& b);

}  // namespace stochz
