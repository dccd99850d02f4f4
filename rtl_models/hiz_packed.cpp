#include "hiz_packed.h"

#include <algorithm>

#include "bit_io.h"

namespace stochz {

namespace {

// Block k's 8 layer bits (bit i = sample 8k + i in layer 1).
uint32_t block_bits(const ZMaskSamples& sel0, int k) {
    uint32_t v = 0;
    for (int i = 0; i < kPackedBlockSamples; ++i)
        if (sel0[size_t(k * kPackedBlockSamples + i)]) v |= 1u << i;
    return v;
}
constexpr uint32_t kBlockAll = (1u << kPackedBlockSamples) - 1;

bool is_mixed(uint32_t bits) { return bits != 0 && bits != kBlockAll; }

// Code of a lower bound k: the largest code whose decoded key is still <= k
// (pack_key_down alone could leave codes unused between two keys, and a
// decode/encode cycle per eviction would then drift the bound down).
// Decoding is monotone in the code, so this is a binary search.
uint32_t lower_code(DepthFormat f, uint32_t k) {
    int lo = pack_key_down(f, k), hi = kPackedOne;  // unpack_key_down(lo) <= k holds
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (unpack_key_down(f, uint16_t(mid)) <= k) lo = mid; else hi = mid - 1;
    }
    return uint32_t(lo);
}
// Upper bound: the smallest code whose decoded key is still >= k.
uint32_t upper_code(DepthFormat f, uint32_t k) {
    int lo = 0, hi = pack_key_up(f, k);  // unpack_key_up(hi) >= k holds
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (unpack_key_up(f, uint16_t(mid)) >= k) hi = mid; else lo = mid + 1;
    }
    return uint32_t(lo);
}

}  // namespace

int packed_mixed_blocks(const ZMaskSamples& sel0) {
    int m = 0;
    for (int k = 0; k < kPackedBlocks; ++k) m += is_mixed(block_bits(sel0, k));
    return m;
}

int packed_mask_cost(const ZMaskSamples& sel0) {
    return 2 * kPackedBlocks + (kPackedBlockSamples - 1) * packed_mixed_blocks(sel0);
}

int packed_force_mask(ZMaskEntry& e) {
    // The farther layer: its bound holds for the other layer's samples too.
    const bool less = e.dir == ZDirection::Less;
    const int far = less ? (e.layer[1] >= e.layer[0] ? 1 : 0) : (e.layer[1] <= e.layer[0] ? 1 : 0);
    struct Cand { int loss, k; };
    Cand c[kPackedBlocks];
    int m = 0;
    for (int k = 0; k < kPackedBlocks; ++k) {
        uint32_t b = block_bits(e.sel0, k);
        if (!is_mixed(b)) continue;
        int ones = __builtin_popcount(b);
        c[m++] = {far == 1 ? kPackedBlockSamples - ones : ones, k};  // samples whose bound loosens
    }
    const int forced = std::max(0, m - kPackedMaxMixedBlocks);
    std::sort(c, c + m, [](const Cand& a, const Cand& b) { return a.loss != b.loss ? a.loss < b.loss : a.k < b.k; });
    for (int j = 0; j < forced; ++j)
        for (int i = 0; i < kPackedBlockSamples; ++i) e.set_layer(c[j].k * kPackedBlockSamples + i, far);
    return forced;
}

int packed_encode(DepthFormat f, const ZMaskEntry& in, uint8_t out[kPackedTileBytes]) {
    ZMaskEntry e = in;
    e.sel1.reset();
    const int forced = packed_force_mask(e);
    const bool less = e.dir == ZDirection::Less;
    // Lower bounds round down, upper bounds up.
    auto lower = [f](uint32_t k) { return lower_code(f, k); };
    auto upper = [f](uint32_t k) { return upper_code(f, k); };
    BitWriter w(out, kPackedTileBytes);
    w.put(less ? lower(e.single) : upper(e.single), 15);
    for (int i = 0; i < 2; ++i) w.put(less ? upper(e.layer[i]) : lower(e.layer[i]), 15);
    w.put(less ? 0u : 1u, 1);
    uint32_t flags = 0;
    for (int k = 0; k < kPackedBlocks; ++k)
        if (is_mixed(block_bits(e.sel0, k))) flags |= 1u << k;
    w.put(flags, kPackedBlocks);
    for (int k = 0; k < kPackedBlocks; ++k) {
        uint32_t b = block_bits(e.sel0, k);
        if ((flags >> k) & 1u) w.put(b, kPackedBlockSamples);
        else w.put(b ? 1u : 0u, 1);
    }
    return forced;
}

ZMaskEntry packed_decode(DepthFormat f, const uint8_t in[kPackedTileBytes]) {
    BitReader r(in, kPackedTileBytes);
    uint32_t single = r.get(15), l0 = r.get(15), l1 = r.get(15);
    ZMaskEntry e;
    e.n_samples = kPackedSamples;
    e.n_layers = 2;
    e.dir = r.get(1) ? ZDirection::Greater : ZDirection::Less;
    const bool less = e.dir == ZDirection::Less;
    auto lower = [f](uint32_t c) { return unpack_key_down(f, uint16_t(c)); };
    auto upper = [f](uint32_t c) { return unpack_key_up(f, uint16_t(c)); };
    e.single = less ? lower(single) : upper(single);
    e.layer[0] = less ? upper(l0) : lower(l0);
    e.layer[1] = less ? upper(l1) : lower(l1);
    e.layer[2] = e.layer[3] = e.layer[1];
    const uint32_t flags = r.get(kPackedBlocks);
    for (int k = 0; k < kPackedBlocks; ++k) {
        uint32_t b = ((flags >> k) & 1u) ? r.get(kPackedBlockSamples) : (r.get(1) ? kBlockAll : 0u);
        for (int i = 0; i < kPackedBlockSamples; ++i) e.sel0[size_t(k * kPackedBlockSamples + i)] = (b >> i) & 1u;
    }
    return e;
}

}  // namespace stochz
