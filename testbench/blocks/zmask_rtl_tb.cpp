// The RTL ZMASK core (rtl/zmask_hiz.sv, Verilated with --sc) against the C++
// core (rtl_models/hiz_zmask, zmask_update_rules) on random operations:
// every compare function, both directions, 2-4 layers, 1-128 samples, with
// and without depth write and the may-discard rule, keys drawn from a narrow
// range (ties, equal bounds, merges) and from the full 32 bits.
#include <gtest/gtest.h>

#include <random>

#include <systemc>

#include "Vzmask_hiz.h"
#include "rtl_models/hiz_zmask.h"
#include "rtl_models/shader_core.h"
#include "tlm/hiz_zmask_rtl.h"

namespace {

using namespace stochz;

struct Op {
    CompareFunc f;
    bool dw, full_cover;
    ZMaskEntry e;
    ZMaskSamples cov;
    uint32_t lo, hi;
};

// A well-formed entry (sel1 empty with two layers, as the core keeps it).
Op random_op(std::mt19937_64& g) {
    Op o;
    auto u = [&](uint64_t n) { return uint64_t(g() % n); };
    const bool narrow = u(4) != 0;
    auto key = [&]() -> uint32_t { return narrow ? uint32_t(1000 + u(24)) : uint32_t(g()); };
    static const int sizes[] = {16, 32, 64, 128};
    const int n = u(5) == 0 ? int(1 + u(128)) : sizes[u(4)];
    const int L = int(2 + u(3));
    o.e = ZMaskEntry::cleared(n, L, key(), u(2) ? ZDirection::Greater : ZDirection::Less);
    o.e.single = key();
    for (int i = 0; i < 4; ++i) o.e.layer[i] = key();
    for (int s = 0; s < n; ++s) o.e.set_layer(s, int(u(uint64_t(L))));
    const int density = int(u(4));
    for (int s = 0; s < 128; ++s) {
        const bool c = density == 0 ? true : density == 1 ? u(8) == 0 : u(2) == 0;
        if (c) o.cov.set(size_t(s));
    }
    if (u(16) == 0) o.cov.reset();
    o.f = CompareFunc(u(8));
    o.dw = u(8) != 0;
    o.full_cover = u(4) != 0;
    uint32_t a = key(), b = key();
    o.lo = std::min(a, b);
    o.hi = std::max(a, b);
    return o;
}

void reference(const Op& o, CoarseDecision& d, ZMaskEntry& u) {
    d = zmask_coarse_test(o.f, o.e, o.cov, o.lo, o.hi).decision;
    u = o.e;
    HizRules r;
    r.full_cover_update = o.full_cover;
    zmask_update_rules(r, o.f, o.dw, u, o.cov, o.lo, o.hi);
}

bool same(const ZMaskEntry& a, const ZMaskEntry& b) {
    if (a.dir != b.dir || a.single != b.single || a.sel0 != b.sel0 || a.sel1 != b.sel1) return false;
    for (int i = 0; i < 4; ++i)
        if (a.layer[i] != b.layer[i]) return false;
    return true;
}

struct Bench : sc_core::sc_module {
    ZmaskRtlAdapter<Vzmask_hiz> rtl;
    uint64_t ops, mismatches = 0, cycles_min = UINT64_MAX, cycles_max = 0;
    std::string first;
    SC_HAS_PROCESS(Bench);
    Bench(sc_core::sc_module_name n, uint64_t count) : sc_module(n), rtl("rtl", 1000.0), ops(count) { SC_THREAD(run); }
    void run() {
        std::mt19937_64 g(20261218);
        for (uint64_t i = 0; i < ops; ++i) {
            const Op o = random_op(g);
            CoarseDecision dr, dc;
            ZMaskEntry ur, uc;
            rtl.run(o.f, o.dw, o.full_cover, o.e, o.cov, o.lo, o.hi, dr, ur);
            reference(o, dc, uc);
            cycles_min = std::min(cycles_min, rtl.last_cycles());
            cycles_max = std::max(cycles_max, rtl.last_cycles());
            if (dr != dc || !same(ur, uc)) {
                if (!mismatches)
                    first = "op " + std::to_string(i) + ": f=" + std::to_string(int(o.f)) + " N=" + std::to_string(o.e.n_samples) +
                            " L=" + std::to_string(o.e.n_layers) + " decision rtl " + std::to_string(int(dr)) + " cpp " +
                            std::to_string(int(dc)) + " single rtl " + std::to_string(ur.single) + " cpp " + std::to_string(uc.single);
                ++mismatches;
            }
        }
    }
};

TEST(ZmaskRtl, MillionRandomOperationsMatchTheCppCore) {
    Bench b("bench", 1000000);
    sc_core::sc_start();
    EXPECT_EQ(b.rtl.operations(), 1000000u);
    EXPECT_EQ(b.mismatches, 0u) << b.first;
    // The handshake: every operation takes the RTL's four cycles.
    EXPECT_EQ(b.cycles_min, 4u);
    EXPECT_EQ(b.cycles_max, 4u);
}

// The worked example of docs/HIZ_ZMASK.md (layered occlusion, N = 32, Less,
// clear 1000), through the RTL: A on samples 0-15 [100, 110], B full [500, 510]
// (samples 0-15 fail), C on 0-15 [300, 310] is culled.
struct Worked : sc_core::sc_module {
    ZmaskRtlAdapter<Vzmask_hiz> rtl;
    CoarseDecision da, db, dc;
    ZMaskEntry after_a, after_b;
    SC_HAS_PROCESS(Worked);
    explicit Worked(sc_core::sc_module_name n) : sc_module(n), rtl("rtl", 1000.0) { SC_THREAD(run); }
    void run() {
        ZMaskEntry e = ZMaskEntry::cleared(32, 2, 1000);
        ZMaskSamples lo16, all;
        for (int s = 0; s < 32; ++s) { all.set(size_t(s)); if (s < 16) lo16.set(size_t(s)); }
        rtl.run(CompareFunc::Less, true, true, e, lo16, 100, 110, da, after_a);
        rtl.run(CompareFunc::Less, true, true, after_a, all, 500, 510, db, after_b);
        ZMaskEntry unused;
        rtl.run(CompareFunc::Less, true, true, after_b, lo16, 300, 310, dc, unused);
    }
};

TEST(ZmaskRtl, LayeredOcclusionWorkedExample) {
    Worked w("worked");
    sc_core::sc_start();
    EXPECT_EQ(w.da, CoarseDecision::Pass);  // the clear buffer: every covered sample passes
    EXPECT_EQ(w.after_a.single, 100u);
    EXPECT_EQ(w.after_a.layer[1], 110u);
    EXPECT_EQ(w.after_a.layer_of(0), 1);
    EXPECT_EQ(w.after_a.layer_of(16), 0);
    EXPECT_EQ(w.db, CoarseDecision::Ambiguous);
    EXPECT_EQ(w.after_b.layer[0], 510u);  // samples 16-31 left layer 0 empty for the triangle
    EXPECT_EQ(w.after_b.layer[1], 110u);
    EXPECT_EQ(w.dc, CoarseDecision::Cull);  // 300 >= zmax of layer 1 (110)
}

}  // namespace
