// ZMASK coarse depth entry (Paper IV §4, Listings 1-4, appendix) and the
// PACKED ZMASK reduced-precision number format (Paper IV §4.1, §5).
//
// One entry bounds the N (<= 128) stored samples of a tile, in order keys
// (depth_format.h). It has L (2..4) layers; every sample belongs to exactly
// one layer (selection mask, bit planes: layer index = sel0 | sel1 << 1).
//   Less representation    (dir = Less):    one zmin, zmax[L]   (Listings 1-4)
//   Greater representation (dir = Greater): zmin[L], one zmax   (mirror, §4
//                                            "Switching Depth Functions")
// Invariant (conservativeness): for every sample s in layer i
//   Less:    single  <= key(s) <= layer[i]
//   Greater: layer[i] <= key(s) <= single
// The Greater representation is implemented as the Less one on mirrored keys
// (k -> ~k), so both directions run the same code and tie-breaks mirror exactly.
// See docs/HIZ_ZMASK.md for the bit layouts, trap fixes and worked examples.
#pragma once
#include <bitset>
#include <cstdint>

#include "depth_format.h"
#include "hiz_core.h"
#include "render_state.h"

namespace stochz {

constexpr int kZMaskMaxSamples = 128;
constexpr int kZMaskMaxLayers = 4;
using ZMaskSamples = std::bitset<kZMaskMaxSamples>;  // bit s = sample s

enum class ZDirection : uint8_t { Less = 0, Greater = 1 };  // the per-tile direction bit

// Representation a compare function wants; Always/NotEqual/Equal/Never keep
// whatever the tile has (returns `current`).
ZDirection wanted_direction(CompareFunc f, ZDirection current);

struct ZMaskEntry {
    int n_samples = 32;  // N, 1..128
    int n_layers = 2;    // L, 2..4
    ZDirection dir = ZDirection::Less;
    uint32_t single = 0;                  // Less: zmin.  Greater: zmax.
    uint32_t layer[kZMaskMaxLayers] = {};  // Less: zmax[i]. Greater: zmin[i].
    ZMaskSamples sel0, sel1;                 // selection bit planes (sel1 only when L > 2)

    // Fast-cleared tile: every sample holds clear_key, all in layer 0.
    static ZMaskEntry cleared(int n_samples, int n_layers, uint32_t clear_key,
                              ZDirection dir = ZDirection::Less);

    ZMaskSamples valid() const;               // bits 0..N-1
    ZMaskSamples layer_mask(int i) const;     // samples of layer i (within valid())
    int layer_of(int s) const;
    void set_layer(int s, int i);
    void assign(const ZMaskSamples& m, int i);  // move the samples of m to layer i
    // Per-sample bounds implied by the entry.
    uint32_t lower_bound(int s) const;
    uint32_t upper_bound(int s) const;
    // Bounds of layer i as an interval, and of the whole tile (non-empty layers).
    CoarseEntry layer_interval(int i) const;
    CoarseEntry tile_interval() const;
};

// Storage of an entry in the HiZ buffer (docs/HIZ_ZMASK.md, "In memory"):
// byte 0 direction, bytes 4-7 the single bound, then the L layer bounds
// (4 bytes each), then the selection bit planes (sel0, then sel1 when L > 2),
// N/8 bytes each, little-endian; the size rounded up to a power of two >= 16.
uint32_t zmask_entry_bytes(int n_samples, int n_layers);
void zmask_store(const ZMaskEntry& e, uint8_t* out);  // zmask_entry_bytes() bytes
ZMaskEntry zmask_load(const uint8_t* in, int n_samples, int n_layers);

// Conservative direction switch (§4): Less -> Greater sets zmax = max of the
// non-empty zmax layers, every zmin layer = zmin, clears the selection mask;
// Greater -> Less mirrors it. No-op if already in `to`.
void convert_direction(ZMaskEntry& e, ZDirection to);

// Listing 1, generalised to L layers and all compare functions: each layer's
// [lo_i, hi_i] is tested against [tri_zmin, tri_zmax] (coarse_test of
// hiz_core.h), and the verdict is spread to the covered samples of that layer.
struct ZMaskTestResult {
    ZMaskSamples pass, fail, ambiguous;  // disjoint, union = covered & valid
    CoarseDecision decision;           // Cull: all covered fail (or none covered);
                                       // Pass: all covered pass; else Ambiguous
};
ZMaskTestResult zmask_coarse_test(CompareFunc f, const ZMaskEntry& e, const ZMaskSamples& covered,
                                  uint32_t tri_zmin, uint32_t tri_zmax);

// Listing 2: the test without the coverage mask, on [min lo, max hi] of the
// non-empty layers.
CoarseDecision zmask_coarse_test_nomask(CompareFunc f, const ZMaskEntry& e, uint32_t tri_zmin,
                                        uint32_t tri_zmax);

// Listing 3 (+ Listing 4 on overflow) generalised: forward update after the
// depth test. `covered` must be the samples that actually went through the
// depth test with this triangle (final coverage: after discard / alpha test;
// coarse-culled samples may stay in, they satisfy the same bound). [tri_zmin,
// tri_zmax] must bound the depth of every covered sample. Switches the
// representation first if f needs the other one.
void zmask_update(CompareFunc f, bool depth_write, ZMaskEntry& e, const ZMaskSamples& covered,
                  uint32_t tri_zmin, uint32_t tri_zmax);

// Listing 4 (prose rule, BRIEF §8): the triangle layer (bound tri_bound, samples
// tri_mask, which leave their layers) has to fit into a full entry: merge
// the closest pair of the L+1 layers. Exposed for unit tests. Works on the Less
// view (tri_bound is a zmax); for Greater entries pass the mirrored operands
// through zmask_update instead.
// Pair order (T,0),(T,1),..,(T,L-1),(0,1),(0,2),..; the smallest distance wins
// and later pairs win ties (for L = 2 exactly: T0 if d_T0 < d_T1 && d_T0 < d_01,
// else T1 if d_T1 < d_01, else 01).
enum class MergeChoice : uint8_t { TriWithLayer, LayerWithLayer };
struct MergeResult {
    MergeChoice choice;
    int a, b;  // TriWithLayer: a = layer. LayerWithLayer: a < b, tri takes slot b
};
MergeResult merge_closest_less(ZMaskEntry& e, uint32_t tri_bound, const ZMaskSamples& tri_mask);

// Exact feedback: what a depth unit can compute from the stored keys of the
// tile *with the entry's current selection mask*: per layer the exact far
// bound (Less: max of the layer's keys; Greater: min), and the exact near
// bound of the tile (Less: min of all keys; Greater: max).
struct ZMaskFeedback {
    ZDirection dir;
    uint32_t single;
    uint32_t layer[kZMaskMaxLayers];
    bool layer_nonempty[kZMaskMaxLayers];
};
ZMaskFeedback zmask_exact_feedback(const ZMaskEntry& e, const uint32_t* keys);
// Tighten by intersection. Conservative as long as no sample changed and the
// selection mask did not change since the feedback was computed (otherwise it
// is ignored: returns false if dir differs).
bool zmask_apply_feedback(ZMaskEntry& e, const ZMaskFeedback& fb);

// ---- PACKED ZMASK number format -------------------------------------------
// 15-bit unsigned reduced float: e = bits 14..11 (4 bits), m = bits 10..0.
//   e = 0:      value = m * 2^-25                 (denormals, step 2^-25)
//   e = 1..15:  value = (2048 + m) * 2^(e - 26)   (= 2^(e-15) * (1 + m/2048))
// Only codes 0 .. 0x7800 are used: 0x7800 = 1.0 exactly; codes above are
// never produced (decoded as 1.0). Every value is V / 2^25 with integer V.
// The codes are monotone in the value, so order keys compare as codes too.
constexpr uint16_t kPackedOne = 0x7800;
uint32_t packed_numerator(uint16_t code);  // V, value = V / 2^25
double packed_value(uint16_t code);        // exact
// Round a depth d in [0,1] (clamped; NaN -> 1) down / up to a code.
uint16_t pack_depth_down(double d);
uint16_t pack_depth_up(double d);
// Same from an order key of format f (exact, no double rounding of unorm).
uint16_t pack_key_down(DepthFormat f, uint32_t key);
uint16_t pack_key_up(DepthFormat f, uint32_t key);
// Back to order keys: largest key whose depth <= value (down), smallest key
// whose depth >= value (up).
uint32_t unpack_key_down(DepthFormat f, uint16_t code);
uint32_t unpack_key_up(DepthFormat f, uint16_t code);
// Quantise an entry to PACKED precision in place, conservatively (near bound
// down, far bounds up), keys stay in format f.
void zmask_quantize_packed(DepthFormat f, ZMaskEntry& e);

}  // namespace stochz
