// The adapter's template body (tlm/hiz_zmask_rtl.h), for each Verilated
// variant of rtl/zmask_hiz.sv: included by hiz_zmask_rtl.cpp for Vzmask_hiz
// and by the testbench for its fault variant.
#pragma once
#include "tlm/hiz_zmask_rtl.h"
#include "tlm/timing.h"

namespace stochz {

template <class V>
ZmaskRtlAdapter<V>::ZmaskRtlAdapter(sc_core::sc_module_name name, double clock_mhz)
    : sc_core::sc_module(name), rtl_("rtl"), period_(cycles(1, clock_mhz)) {
    rtl_.clk(clk_);
    rtl_.rst_n(rst_n_);
    rtl_.in_valid(in_valid_);
    rtl_.in_ready(in_ready_);
    rtl_.in_func(in_func_);
    rtl_.in_depth_write(in_depth_write_);
    rtl_.in_full_cover(in_full_cover_);
    rtl_.in_n_samples(in_n_samples_);
    rtl_.in_n_layers(in_n_layers_);
    rtl_.in_dir(in_dir_);
    rtl_.in_single(in_single_);
    rtl_.in_layer0(in_layer_[0]);
    rtl_.in_layer1(in_layer_[1]);
    rtl_.in_layer2(in_layer_[2]);
    rtl_.in_layer3(in_layer_[3]);
    rtl_.in_sel0(in_sel0_);
    rtl_.in_sel1(in_sel1_);
    rtl_.in_covered(in_covered_);
    rtl_.in_lo(in_lo_);
    rtl_.in_hi(in_hi_);
    rtl_.out_valid(out_valid_);
    rtl_.out_decision(out_decision_);
    rtl_.out_dir(out_dir_);
    rtl_.out_single(out_single_);
    rtl_.out_layer0(out_layer_[0]);
    rtl_.out_layer1(out_layer_[1]);
    rtl_.out_layer2(out_layer_[2]);
    rtl_.out_layer3(out_layer_[3]);
    rtl_.out_sel0(out_sel0_);
    rtl_.out_sel1(out_sel1_);
}

// One clock level, one delta cycle: the RTL's method runs on the edge in the
// next delta (SystemC evaluates methods before threads), and its registered
// outputs reach their signals in that delta's update, so they are read after
// the following edge (they only change on rising edges).
template <class V>
void ZmaskRtlAdapter<V>::edge(bool level) {
    clk_.write(level);
    sc_core::wait(sc_core::SC_ZERO_TIME);
}

template <class V>
sc_core::sc_time ZmaskRtlAdapter<V>::run(CompareFunc f, bool depth_write, bool full_cover_update, const ZMaskEntry& e,
                                         const ZMaskSamples& covered, uint32_t lo, uint32_t hi, CoarseDecision& decision,
                                         ZMaskEntry& updated) {
    if (!reset_done_) {
        rst_n_.write(false);
        edge(false);
        edge(true);
        edge(false);
        rst_n_.write(true);
        edge(false);
        reset_done_ = true;
    }
    in_func_.write(uint32_t(f));
    in_depth_write_.write(depth_write);
    in_full_cover_.write(full_cover_update);
    in_n_samples_.write(uint32_t(e.n_samples));
    in_n_layers_.write(uint32_t(e.n_layers));
    in_dir_.write(e.dir == ZDirection::Greater);
    in_single_.write(e.single);
    for (int i = 0; i < 4; ++i) in_layer_[i].write(e.layer[i]);
    in_sel0_.write(to_bv(e.sel0));
    in_sel1_.write(to_bv(e.sel1));
    in_covered_.write(to_bv(covered));
    in_lo_.write(lo);
    in_hi_.write(hi);
    in_valid_.write(true);
    if (!in_ready_.read()) SC_REPORT_FATAL(name(), "the ZMASK RTL is not ready for a new operation");
    uint64_t n = 0;
    for (;;) {
        edge(true);  // rising edge: the RTL takes the operation (first; inputs change with it) or advances
        ++n;
        in_valid_.write(false);
        edge(false);  // the outputs of that rising edge are readable now
        if (out_valid_.read()) break;
        if (n > 64) SC_REPORT_FATAL(name(), "the ZMASK RTL gave no result within 64 cycles");
    }
    decision = CoarseDecision(out_decision_.read());
    updated = e;
    updated.dir = out_dir_.read() ? ZDirection::Greater : ZDirection::Less;
    updated.single = out_single_.read();
    for (int i = 0; i < 4; ++i) updated.layer[i] = out_layer_[i].read();
    updated.sel0 = from_bv(out_sel0_.read());
    updated.sel1 = from_bv(out_sel1_.read());
    ++ops_;
    cycles_ += n;
    last_ = n;
    return period_ * double(n);
}

}  // namespace stochz
