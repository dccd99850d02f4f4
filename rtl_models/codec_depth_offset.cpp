#include "codec_depth_offset.h"

#include <algorithm>
#include <cstdio>


namespace stochz {

// Layout of an L-line DO tile (LSB-first, docs/CODECS_SAMPLE.md):
//   [0, R)        ref A      R = ref_bits (16: quantised key, 32: key)
//   [R, 2R)       ref B
//   [2R, 2R+S)    selector bits m, sample order
//   then S residuals of n bits each, sample order; zero padding to 512 L.
// A <= B: no cleared samples, zmin = A, zmax = B. A > B: the tile has cleared
// samples, zmin = B, zmax = A, and the code (m = 1, r = 2^n - 1) means
// "cleared" (a value zmax - (2^n - 1) is then sent as zmin + r). The clear
// flag costs no bit, so Paper I's 6/14/22-bit budget holds even at R = 32.
namespace {

struct Refs {
    uint32_t lo, hi;  // keys; every non-cleared sample in [lo, hi]
};

// Quantisation of refs to `ref_bits` (Paper I: 16 bits): lo rounds down,
// hi rounds up in key space, so residuals stay non-negative.
struct RefQuant {
    uint32_t shift;  // key bits dropped
    uint32_t qmax;   // largest stored ref value
    RefQuant(DepthFormat f, uint32_t ref_bits) {
        const uint32_t kb = key_bits(f);
        shift = ref_bits >= kb ? 0 : kb - ref_bits;
        qmax = key_max(f) >> shift;
    }
    uint32_t q_lo(uint32_t key) const { return key >> shift; }
    uint32_t q_hi(uint32_t key) const { return key >> shift; }
    uint32_t lo(uint32_t q) const { return q << shift; }
    uint32_t hi(uint32_t q) const { return shift ? (q << shift) | ((1u << shift) - 1u) : q; }
};

}  // namespace

DepthOffsetCodec::DepthOffsetCodec(uint32_t ref_bits, bool opportunistic)
    : ref_bits_(ref_bits), opportunistic_(opportunistic) {}

int DepthOffsetCodec::residual_bits(uint32_t samples, uint32_t lines, uint32_t ref_bits) {
    if (samples == 0) return -1;
    const int64_t avail = int64_t(lines) * kLineBytes * 8 - 2 * int64_t(ref_bits);
    if (avail < int64_t(samples)) return -1;
    return int(avail / samples) - 1;
}

uint32_t DepthOffsetCodec::max_mode(const TileContext& ctx) {
    const uint32_t raw = ctx.raw_lines();
    return raw <= 1 ? 0 : std::min<uint32_t>(raw - 1, 15);
}

const char* DepthOffsetCodec::mode_name(uint8_t mode) const {
    if (mode == 0) return "raw";
    if (mode > 15) return "invalid";
    const int n = residual_bits(last_samples_, mode, ref_bits_);
    if (n < 0) return "invalid";
    std::snprintf(name_buf_[mode], sizeof name_buf_[mode], "do%d", n);
    return name_buf_[mode];
}

CompressResult DepthOffsetCodec::compress_with_refs(const TileContext& ctx, const uint32_t* words, uint32_t lo,
                                                    uint32_t hi, uint32_t max_lines, uint8_t* out) {
    CompressResult res;
    const uint32_t S = ctx.n;
    last_samples_ = S;
    const RefQuant rq(ctx.format, ref_bits_);
    const uint32_t kmax = key_max(ctx.format);
    bool any_clear = false;
    for (uint32_t i = 0; i < S; ++i) {
        if (words[i] == ctx.clear_word) {
            any_clear = true;
            continue;
        }
        const uint32_t k = depth_key(ctx.format, words[i]);
        if (k > kmax || k < lo || k > hi) return res;  // not a word of this format / refs do not bound it
    }
    // Stored refs (conservative quantisation), then the order that carries the clear flag.
    uint32_t qa, qb;
    if (lo > hi) {  // no non-cleared sample: any strictly decreasing pair, all codes "cleared"
        qa = 1;
        qb = 0;
    } else {
        qa = rq.q_lo(lo);
        qb = rq.q_hi(hi);
        if (any_clear) {
            if (qa == qb) {  // widen by one step (still conservative) so that A > B is possible
                if (qb < rq.qmax) ++qb;
                else --qa;
            }
            std::swap(qa, qb);
        }
    }
    const uint32_t zmin = rq.lo(std::min(qa, qb)), zmax = rq.hi(std::max(qa, qb));

    // Fewest residual bits every sample needs: the smaller of its two offsets
    // (with clears, offset from zmax may not be the reserved 2^n - 1).
    uint32_t need = 0;
    for (uint32_t i = 0; i < S; ++i) {
        if (words[i] == ctx.clear_word) continue;
        const uint32_t k = depth_key(ctx.format, words[i]);
        const uint32_t na = bit_length(uint64_t(k) - zmin);
        const uint32_t nb = bit_length(uint64_t(zmax) - k + (any_clear ? 1 : 0));
        need = std::max(need, std::min(na, nb));
    }

    const uint32_t top = std::min(max_mode(ctx), max_lines);
    uint32_t L = 0;
    int n = -1;
    for (uint32_t l = 1; l <= top; ++l) {
        const int nb = residual_bits(S, l, ref_bits_);
        if (nb >= 0 && uint32_t(nb) >= need) {
            L = l;
            n = nb;
            break;
        }
    }
    if (L == 0) return res;

    BitWriter bw(out, L * kLineBytes);
    bw.put(qa, ref_bits_);
    bw.put(qb, ref_bits_);
    const uint64_t rmax = (uint64_t(1) << n) - 1;  // n <= 30 since L < raw_lines
    // Selector pass then residual pass: zmin first, zmax only where needed
    // (Paper I: one reference suffices for most tiles).
    for (uint32_t i = 0; i < S; ++i) {
        uint32_t m = 1;
        if (words[i] != ctx.clear_word) {
            const uint64_t a = uint64_t(depth_key(ctx.format, words[i])) - zmin;
            m = a <= rmax ? 0 : 1;
        }
        bw.put(m, 1);
    }
    for (uint32_t i = 0; i < S; ++i) {
        uint64_t r = rmax;  // cleared
        if (words[i] != ctx.clear_word) {
            const uint32_t k = depth_key(ctx.format, words[i]);
            const uint64_t a = uint64_t(k) - zmin;
            r = a <= rmax ? a : uint64_t(zmax) - k;
        }
        bw.put(uint32_t(r), uint32_t(n));
    }
    res.ok = true;
    res.mode = uint8_t(L);
    res.lines = L;
    return res;
}

CompressResult DepthOffsetCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    last_samples_ = ctx.n;
    // Brute force (Paper I §3.2.1): exact min/max over the non-cleared samples.
    auto brute = [&]() {
        uint32_t lo = 0xffffffffu, hi = 0;
        for (uint32_t i = 0; i < ctx.n; ++i) {
            if (in.words[i] == ctx.clear_word) continue;
            const uint32_t k = depth_key(ctx.format, in.words[i]);
            lo = std::min(lo, k);
            hi = std::max(hi, k);
        }
        return Refs{lo, hi};
    };
    const RefHint* h = in.hint;
    if (opportunistic_ && h) {
        // Opportunistic (Paper I §3.2.2): grow the previous refs by the
        // triangle's HiZ bounds, or take the triangle's alone if it covered
        // the tile; no min/max scan.
        bool usable = true;
        Refs r{};
        if (h->tri_valid && h->tri_covers_tile) r = {h->tri_lo, h->tri_hi};
        else if (h->prev_valid && h->tri_valid) r = {std::min(h->prev_lo, h->tri_lo), std::max(h->prev_hi, h->tri_hi)};
        else if (h->prev_valid) r = {h->prev_lo, h->prev_hi};
        else usable = false;
        if (usable && r.lo <= r.hi) {
            // The hint must bound every non-cleared sample; a violated hint
            // (a bug upstream) falls back to brute force rather than lose data.
            bool bounded = true;
            for (uint32_t i = 0; i < ctx.n && bounded; ++i) {
                if (in.words[i] == ctx.clear_word) continue;
                const uint32_t k = depth_key(ctx.format, in.words[i]);
                bounded = k >= r.lo && k <= r.hi;
            }
            if (bounded) {
                ++hinted_;
                return compress_with_refs(ctx, in.words, r.lo, r.hi, 15, out);
            }
            ++hint_violations_;
        }
    }
    const Refs r = brute();
    return compress_with_refs(ctx, in.words, r.lo, r.hi, 15, out);
}

bool DepthOffsetCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                                  TileSamples& out) {
    out.refs_valid = false;
    const uint32_t S = ctx.n;
    last_samples_ = S;
    if (mode == 0 || mode > max_mode(ctx) || lines != mode) return false;
    const int n = residual_bits(S, lines, ref_bits_);
    if (n < 0) return false;
    const RefQuant rq(ctx.format, ref_bits_);
    BitReader br(in, lines * kLineBytes);
    const uint32_t qa = br.get(ref_bits_), qb = br.get(ref_bits_);
    if (qa > rq.qmax || qb > rq.qmax) return false;
    const bool clears = qa > qb;
    const uint32_t zmin = rq.lo(std::min(qa, qb)), zmax = rq.hi(std::max(qa, qb));
    const uint64_t rmax = (uint64_t(1) << n) - 1;
    // Selector bits first (they precede the residuals), kept in the output
    // words temporarily to avoid a second buffer.
    for (uint32_t i = 0; i < S; ++i) out.words[i] = br.get(1);
    bool any_value = false;
    for (uint32_t i = 0; i < S; ++i) {
        const uint64_t r = br.get(uint32_t(n));
        const uint32_t m = out.words[i];
        if (clears && m == 1 && r == rmax) {
            out.words[i] = ctx.clear_word;
            continue;
        }
        // The encoder only emits values inside [zmin, zmax]; anything else is malformed.
        if (r > uint64_t(zmax) - zmin) return false;
        const uint32_t k = m == 0 ? uint32_t(zmin + r) : uint32_t(zmax - r);
        out.words[i] = key_to_stored(ctx.format, k);
        if (out.words[i] == ctx.clear_word) return false;  // cleared samples use the clear code
        any_value = true;
    }
    if (br.overrun()) return false;
    // Padding must be zero (cheap integrity check; the encoder writes zeros).
    if (!br.rest_is_zero()) return false;  // the encoder leaves the padding zero
    out.refs_valid = any_value;  // an all-cleared tile has no meaningful refs
    out.ref_lo = zmin;
    out.ref_hi = zmax;
    return true;
}

}  // namespace stochz
