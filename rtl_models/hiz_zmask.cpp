#include "hiz_zmask.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace stochz {

namespace {

uint32_t absdiff(uint32_t a, uint32_t b) { return a > b ? a - b : b - a; }

// Compare function seen on mirrored keys (k -> ~k reverses the order).
CompareFunc mirror_func(CompareFunc f) {
    switch (f) {
        case CompareFunc::Less: return CompareFunc::Greater;
        case CompareFunc::LessEqual: return CompareFunc::GreaterEqual;
        case CompareFunc::Greater: return CompareFunc::Less;
        case CompareFunc::GreaterEqual: return CompareFunc::LessEqual;
        default: return f;  // Never, Equal, NotEqual, Always are symmetric
    }
}

// Mirror the stored bounds in place: a Greater entry becomes a Less entry on
// keys ~k (and back). Masks are unchanged.
void mirror_values(ZMaskEntry& e) {
    e.single = ~e.single;
    for (int i = 0; i < e.n_layers; ++i) e.layer[i] = ~e.layer[i];
}

// Listing 3 generalised, on the Less view. f in {Less, LessEqual, Always, NotEqual}.
void update_less_view(CompareFunc f, ZMaskEntry& e, const ZMaskSamples& cov, uint32_t lo,
                      uint32_t hi) {
    const ZMaskSamples valid = e.valid();
    ZMaskSamples c = cov & valid;
    if (c.none()) return;
    e.single = std::min(e.single, lo);  // Section 3 zmin update
    ZMaskSamples tri;
    switch (f) {
        case CompareFunc::Less:
        case CompareFunc::LessEqual:
            // A covered sample ends at most min(zmax_i, tri.zMax): if it passed it
            // holds the new depth <= tri.zMax, if it failed old <= new <= tri.zMax.
            for (int i = 0; i < e.n_layers; ++i)
                if (hi < e.layer[i]) tri |= c & e.layer_mask(i);
            break;
        case CompareFunc::Always:
            tri = c;  // every covered sample now holds a value in [lo, hi]
            if (c == valid) e.single = lo;
            break;
        case CompareFunc::NotEqual:
            // Either the old value or the new one: raise the touched layers.
            for (int i = 0; i < e.n_layers; ++i)
                if ((c & e.layer_mask(i)).any()) e.layer[i] = std::max(e.layer[i], hi);
            return;
        default: return;
    }
    if (tri.none()) return;
    // Layers left with samples once the triangle layer took its samples.
    int free_slot = -1;
    for (int i = 0; i < e.n_layers; ++i)
        if ((e.layer_mask(i) & ~tri).none()) { free_slot = i; break; }
    if (free_slot >= 0) {  // Listing 3: "layer i is empty and is replaced"
        e.layer[free_slot] = hi;
        e.assign(tri, free_slot);
        return;
    }
    merge_closest_less(e, hi, tri);
}

}  // namespace

ZDirection wanted_direction(CompareFunc f, ZDirection current) {
    switch (f) {
        case CompareFunc::Less:
        case CompareFunc::LessEqual: return ZDirection::Less;
        case CompareFunc::Greater:
        case CompareFunc::GreaterEqual: return ZDirection::Greater;
        default: return current;
    }
}

ZMaskEntry ZMaskEntry::cleared(int n_samples, int n_layers, uint32_t clear_key, ZDirection dir) {
    ZMaskEntry e;
    e.n_samples = std::clamp(n_samples, 1, kZMaskMaxSamples);
    e.n_layers = std::clamp(n_layers, 2, kZMaskMaxLayers);
    e.dir = dir;
    e.single = clear_key;
    for (int i = 0; i < kZMaskMaxLayers; ++i) e.layer[i] = clear_key;
    return e;
}

ZMaskSamples ZMaskEntry::valid() const {
    ZMaskSamples m;
    for (int s = 0; s < n_samples; ++s) m.set(s);
    return m;
}

ZMaskSamples ZMaskEntry::layer_mask(int i) const {
    ZMaskSamples m0 = (i & 1) ? sel0 : ~sel0;
    ZMaskSamples m1 = (i & 2) ? sel1 : ~sel1;
    return m0 & m1 & valid();
}

int ZMaskEntry::layer_of(int s) const { return int(sel0[s]) | (int(sel1[s]) << 1); }

void ZMaskEntry::set_layer(int s, int i) {
    sel0[s] = (i & 1) != 0;
    sel1[s] = (i & 2) != 0;
}

void ZMaskEntry::assign(const ZMaskSamples& m, int i) {
    if (i & 1) sel0 |= m; else sel0 &= ~m;
    if (i & 2) sel1 |= m; else sel1 &= ~m;
}

uint32_t ZMaskEntry::lower_bound(int s) const {
    return dir == ZDirection::Less ? single : layer[layer_of(s)];
}

uint32_t ZMaskEntry::upper_bound(int s) const {
    return dir == ZDirection::Less ? layer[layer_of(s)] : single;
}

CoarseEntry ZMaskEntry::layer_interval(int i) const {
    return dir == ZDirection::Less ? CoarseEntry{single, layer[i]} : CoarseEntry{layer[i], single};
}

CoarseEntry ZMaskEntry::tile_interval() const {
    CoarseEntry t{UINT32_MAX, 0};
    bool any = false;
    for (int i = 0; i < n_layers; ++i) {
        if (layer_mask(i).none()) continue;
        CoarseEntry l = layer_interval(i);
        t.zmin_key = std::min(t.zmin_key, l.zmin_key);
        t.zmax_key = std::max(t.zmax_key, l.zmax_key);
        any = true;
    }
    return any ? t : layer_interval(0);
}

void convert_direction(ZMaskEntry& e, ZDirection to) {
    if (e.dir == to) return;
    CoarseEntry t = e.tile_interval();  // [zmin, max zmax_i] or [min zmin_i, zmax]
    e.dir = to;
    e.single = to == ZDirection::Less ? t.zmin_key : t.zmax_key;
    const uint32_t l = to == ZDirection::Less ? t.zmax_key : t.zmin_key;
    for (int i = 0; i < kZMaskMaxLayers; ++i) e.layer[i] = l;
    e.sel0.reset();
    e.sel1.reset();
}

ZMaskTestResult zmask_coarse_test(CompareFunc f, const ZMaskEntry& e, const ZMaskSamples& covered,
                                  uint32_t lo, uint32_t hi) {
    ZMaskTestResult r;
    const ZMaskSamples c = covered & e.valid();
    for (int i = 0; i < e.n_layers; ++i) {
        ZMaskSamples m = c & e.layer_mask(i);
        if (m.none()) continue;
        switch (coarse_test(f, e.layer_interval(i), lo, hi)) {
            case CoarseDecision::Pass: r.pass |= m; break;
            case CoarseDecision::Cull: r.fail |= m; break;
            default: r.ambiguous |= m; break;
        }
    }
    if (r.fail == c) r.decision = CoarseDecision::Cull;  // includes "nothing covered"
    else if (r.pass == c) r.decision = CoarseDecision::Pass;
    else r.decision = CoarseDecision::Ambiguous;
    return r;
}

CoarseDecision zmask_coarse_test_nomask(CompareFunc f, const ZMaskEntry& e, uint32_t lo,
                                        uint32_t hi) {
    return coarse_test(f, e.tile_interval(), lo, hi);
}

void zmask_update(CompareFunc f, bool depth_write, ZMaskEntry& e, const ZMaskSamples& covered,
                  uint32_t lo, uint32_t hi) {
    if (!depth_write || f == CompareFunc::Never || f == CompareFunc::Equal) return;
    convert_direction(e, wanted_direction(f, e.dir));
    if (e.dir == ZDirection::Less) {
        update_less_view(f, e, covered, lo, hi);
        return;
    }
    mirror_values(e);
    update_less_view(mirror_func(f), e, covered, ~hi, ~lo);
    mirror_values(e);
}

MergeResult merge_closest_less(ZMaskEntry& e, uint32_t tri_bound, const ZMaskSamples& tri_mask) {
    const int L = e.n_layers;
    // Candidate pairs in order; the smallest distance wins, later pairs win ties.
    MergeResult best{MergeChoice::TriWithLayer, 0, 0};
    uint32_t best_d = UINT32_MAX;
    bool have = false;
    for (int i = 0; i < L; ++i) {
        uint32_t d = absdiff(tri_bound, e.layer[i]);
        if (!have || d <= best_d) { best = {MergeChoice::TriWithLayer, i, 0}; best_d = d; have = true; }
    }
    for (int a = 0; a < L; ++a)
        for (int b = a + 1; b < L; ++b) {
            uint32_t d = absdiff(e.layer[a], e.layer[b]);
            if (d <= best_d) { best = {MergeChoice::LayerWithLayer, a, b}; best_d = d; }
        }
    if (best.choice == MergeChoice::TriWithLayer) {
        e.layer[best.a] = std::max(e.layer[best.a], tri_bound);
        e.assign(tri_mask, best.a);
    } else {
        ZMaskSamples mb = e.layer_mask(best.b) & ~tri_mask;
        e.layer[best.a] = std::max(e.layer[best.a], e.layer[best.b]);
        e.assign(mb, best.a);
        e.layer[best.b] = tri_bound;
        e.assign(tri_mask, best.b);
    }
    return best;
}

ZMaskFeedback zmask_exact_feedback(const ZMaskEntry& e, const uint32_t* keys) {
    ZMaskFeedback fb{};
    fb.dir = e.dir;
    const bool less = e.dir == ZDirection::Less;
    fb.single = less ? UINT32_MAX : 0;
    for (int i = 0; i < kZMaskMaxLayers; ++i) fb.layer[i] = less ? 0 : UINT32_MAX;
    for (int s = 0; s < e.n_samples; ++s) {
        int i = e.layer_of(s);
        fb.layer_nonempty[i] = true;
        if (less) {
            fb.single = std::min(fb.single, keys[s]);
            fb.layer[i] = std::max(fb.layer[i], keys[s]);
        } else {
            fb.single = std::max(fb.single, keys[s]);
            fb.layer[i] = std::min(fb.layer[i], keys[s]);
        }
    }
    return fb;
}

bool zmask_apply_feedback(ZMaskEntry& e, const ZMaskFeedback& fb) {
    if (fb.dir != e.dir) return false;
    const bool less = e.dir == ZDirection::Less;
    e.single = less ? std::max(e.single, fb.single) : std::min(e.single, fb.single);
    for (int i = 0; i < e.n_layers; ++i) {
        if (!fb.layer_nonempty[i]) continue;
        e.layer[i] = less ? std::min(e.layer[i], fb.layer[i]) : std::max(e.layer[i], fb.layer[i]);
    }
    return true;
}

// ---- PACKED ZMASK number format -------------------------------------------

namespace {

constexpr uint64_t kTwo25 = uint64_t(1) << 25;


int unorm_bits_of(DepthFormat f) {
    switch (f) {
        case DepthFormat::Unorm16: return 16;
        case DepthFormat::Unorm24: return 24;
        case DepthFormat::Unorm32: return 32;
        default: return 0;
    }
}

// Sign of value(code) - depth(key), exactly. Depths are clamped to [0, 1].
template <class Cmp>
uint16_t largest_code_le(Cmp cmp) {  // largest code with cmp(code) <= 0 (0 if none)
    int lo = 0, hi = kPackedOne;
    if (cmp(uint16_t(0)) > 0) return 0;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (cmp(uint16_t(mid)) <= 0) lo = mid; else hi = mid - 1;
    }
    return uint16_t(lo);
}
template <class Cmp>
uint16_t smallest_code_ge(Cmp cmp) {  // smallest code with cmp(code) >= 0 (1.0 if none)
    int lo = 0, hi = kPackedOne;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (cmp(uint16_t(mid)) >= 0) hi = mid; else lo = mid + 1;
    }
    return uint16_t(lo);
}

int sign_of(double a, double b) { return a < b ? -1 : (a > b ? 1 : 0); }

// Comparator value(code) vs depth of key in format f, exact.
struct KeyCmp {
    DepthFormat f;
    uint32_t key;
    int operator()(uint16_t code) const {
        const uint64_t V = packed_numerator(code);
        const int b = unorm_bits_of(f);
        if (b) {
            const uint64_t maxk = (uint64_t(1) << b) - 1;
            const uint64_t k = std::min<uint64_t>(key, maxk);
            const uint64_t lhs = V * maxk, rhs = k * kTwo25;  // < 2^58
            return lhs < rhs ? -1 : (lhs > rhs ? 1 : 0);
        }
        const double v = double(V) / double(kTwo25);
        if (f == DepthFormat::Float32) {
            float d = bits_float(key);
            if (!(d >= 0.0f)) d = std::isnan(d) ? 1.0f : 0.0f;
            return sign_of(v, std::min(double(d), 1.0));
        }
        // Complementary: depth = 1 - c with c = float(~key); v vs 1 - c  <=>  c vs 1 - v.
        float c = bits_float(~key);
        if (!(c >= 0.0f)) c = 0.0f;
        const double cc = std::min(double(c), 1.0);
        const double one_minus_v = double(kTwo25 - V) / double(kTwo25);  // exact
        return sign_of(cc, one_minus_v);
    }
};

}  // namespace

uint32_t packed_numerator(uint16_t code) {
    if (code > kPackedOne) code = kPackedOne;
    const uint32_t e = code >> 11, m = code & 2047u;
    return e == 0 ? m : (2048u + m) << (e - 1);
}

double packed_value(uint16_t code) { return double(packed_numerator(code)) / double(kTwo25); }

uint16_t pack_depth_down(double d) {
    if (std::isnan(d)) d = 1.0;
    d = std::clamp(d, 0.0, 1.0);
    return largest_code_le([d](uint16_t c) { return sign_of(packed_value(c), d); });
}

uint16_t pack_depth_up(double d) {
    if (std::isnan(d)) d = 1.0;
    d = std::clamp(d, 0.0, 1.0);
    return smallest_code_ge([d](uint16_t c) { return sign_of(packed_value(c), d); });
}

uint16_t pack_key_down(DepthFormat f, uint32_t key) { return largest_code_le(KeyCmp{f, key}); }
uint16_t pack_key_up(DepthFormat f, uint32_t key) { return smallest_code_ge(KeyCmp{f, key}); }

uint32_t unpack_key_down(DepthFormat f, uint16_t code) {
    const uint64_t V = packed_numerator(code);
    const int b = unorm_bits_of(f);
    if (b) return uint32_t(V * ((uint64_t(1) << b) - 1) / kTwo25);  // floor
    const double v = double(V) / double(kTwo25);
    if (f == DepthFormat::Float32) return float_bits(float(v));  // exact (<= 12 bits)
    // Largest depth <= v  <=>  smallest c >= 1 - v.
    const double x = double(kTwo25 - V) / double(kTwo25);
    float c = float(x);
    if (double(c) < x) c = std::nextafter(c, 2.0f);
    return ~float_bits(c + 0.0f);
}

uint32_t unpack_key_up(DepthFormat f, uint16_t code) {
    const uint64_t V = packed_numerator(code);
    const int b = unorm_bits_of(f);
    if (b) return uint32_t((V * ((uint64_t(1) << b) - 1) + kTwo25 - 1) / kTwo25);  // ceil
    const double v = double(V) / double(kTwo25);
    if (f == DepthFormat::Float32) return float_bits(float(v));
    // Smallest depth >= v  <=>  largest c <= 1 - v.
    const double x = double(kTwo25 - V) / double(kTwo25);
    float c = float(x);
    if (double(c) > x) c = std::nextafter(c, 0.0f);
    return ~float_bits(c + 0.0f);
}

void zmask_quantize_packed(DepthFormat f, ZMaskEntry& e) {
    auto down = [f](uint32_t k) { return unpack_key_down(f, pack_key_down(f, k)); };
    auto up = [f](uint32_t k) { return unpack_key_up(f, pack_key_up(f, k)); };
    const bool less = e.dir == ZDirection::Less;
    e.single = less ? down(e.single) : up(e.single);
    for (int i = 0; i < e.n_layers; ++i) e.layer[i] = less ? up(e.layer[i]) : down(e.layer[i]);
}

uint32_t zmask_entry_bytes(int n, int layers) {
    uint32_t planes = layers > 2 ? 2 : 1;
    uint32_t bytes = 4 + 4 + 4 * uint32_t(layers) + planes * uint32_t((n + 7) / 8);
    uint32_t size = 16;
    while (size < bytes) size *= 2;
    return size;
}

void zmask_store(const ZMaskEntry& e, uint8_t* out) {
    const uint32_t size = zmask_entry_bytes(e.n_samples, e.n_layers);
    std::memset(out, 0, size);
    out[0] = uint8_t(e.dir);
    std::memcpy(out + 4, &e.single, 4);
    for (int i = 0; i < e.n_layers; ++i) std::memcpy(out + 8 + 4 * i, &e.layer[i], 4);
    uint8_t* p = out + 8 + 4 * e.n_layers;
    const int nb = (e.n_samples + 7) / 8;
    for (int s = 0; s < e.n_samples; ++s) {
        if (e.sel0[size_t(s)]) p[s / 8] |= uint8_t(1u << (s % 8));
        if (e.n_layers > 2 && e.sel1[size_t(s)]) p[nb + s / 8] |= uint8_t(1u << (s % 8));
    }
}

ZMaskEntry zmask_load(const uint8_t* in, int n, int layers) {
    ZMaskEntry e;
    e.n_samples = n;
    e.n_layers = layers;
    e.dir = in[0] ? ZDirection::Greater : ZDirection::Less;
    std::memcpy(&e.single, in + 4, 4);
    for (int i = 0; i < layers; ++i) std::memcpy(&e.layer[i], in + 8 + 4 * i, 4);
    const uint8_t* p = in + 8 + 4 * layers;
    const int nb = (n + 7) / 8;
    for (int s = 0; s < n; ++s) {
        e.sel0[size_t(s)] = (p[s / 8] >> (s % 8)) & 1u;
        if (layers > 2) e.sel1[size_t(s)] = (p[nb + s / 8] >> (s % 8)) & 1u;
    }
    return e;
}

}  // namespace stochz
