#include "codec_anchor.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

#include "codec_depth_offset.h"  // key_max, bit_length

namespace stochz {

// Layout of an L-line anchor tile (LSB-first):
//   bit 0            planes - 1
//   per plane        anchor index (ceil(log2 S) bits), anchor key 32, dx 32, dy 32 (two's complement)
//   planes == 2      S selector bits (sample order)
//   S residuals of k bits: v = e + (2^(k-1) - 1), e = key - prediction;
//                    v = 2^k - 1 is "cleared" (as Paper II); zero padding.
// Coordinates: the sample's site on the 1/256 pixel grid when the tile
// context has sites, else its pixel centre; both ends use the same rule.

uint32_t AnchorCodec::plane_bits(uint32_t S) { return bit_length(S > 1 ? S - 1 : 0) + 96; }

int AnchorCodec::residual_bits(uint32_t S, uint32_t lines, uint32_t planes) {
    if (S == 0 || planes < 1 || planes > 2) return -1;
    const int64_t avail = int64_t(lines) * 512 - 1 - int64_t(planes) * plane_bits(S) - int64_t(planes - 1) * S;
    if (avail < int64_t(S)) return -1;
    return int(std::min<int64_t>(avail / S, 32));
}

uint32_t AnchorCodec::max_mode(const TileContext& ctx) {
    const uint32_t raw = ctx.raw_lines();
    return raw <= 1 ? 0 : std::min<uint32_t>(raw - 1, 15);
}

const char* AnchorCodec::mode_name(uint8_t mode) const {
    if (mode == 0) return "raw";
    if (mode > 15) return "invalid";
    const int k = residual_bits(last_samples_, mode, 1);
    if (k < 0) return "invalid";
    std::snprintf(name_buf_[mode], sizeof name_buf_[mode], "anchor%d", k);
    return name_buf_[mode];
}

void AnchorCodec::coords(const TileContext& ctx) {
    X_.resize(ctx.n);
    Y_.resize(ctx.n);
    const uint32_t per_px = std::max<uint32_t>(ctx.tile_n, 1), w = std::max<uint32_t>(ctx.tile_w, 1);
    for (uint32_t i = 0; i < ctx.n; ++i) {
        if (ctx.sites) {
            const SampleSite& s = ctx.sites[i];
            // Sites lie on the 1/256 grid; clamp wild values so products stay in int64.
            X_[i] = std::llround(std::clamp(double(s.x), -1e6, 1e6) * 256.0);
            Y_[i] = std::llround(std::clamp(double(s.y), -1e6, 1e6) * 256.0);
        } else {
            const uint32_t px = i / per_px;
            X_[i] = int64_t(px % w) * 256 + 128;
            Y_[i] = int64_t(px / w) * 256 + 128;
        }
    }
}

namespace {
int32_t q32(double v) {
    if (!(v == v)) return 0;
    if (v >= 2147483647.0) return INT32_MAX;
    if (v <= -2147483648.0) return INT32_MIN;
    return int32_t(std::llround(v));
}
}  // namespace

// The plane through the anchor and its nearest neighbours in x and y (same
// slot, adjacent pixel; of the two sides the one closer in depth, so an
// anchor at a surface's edge looks into its own surface).
AnchorCodec::Plane AnchorCodec::plane_at(const TileContext& ctx, const uint32_t* words, uint32_t a) const {
    Plane p;
    p.anchor = a;
    p.key = keys_[a];
    const int per_px = int(std::max<uint32_t>(ctx.tile_n, 1)), w = int(std::max<uint32_t>(ctx.tile_w, 1));
    const int h = int(ctx.n) / (per_px * w);
    const int px = int(a) / per_px, slot = int(a) % per_px, lx = px % w, ly = px / w;
    auto pick = [&](int dxp, int dyp) -> int {
        int best = -1;
        uint64_t bestd = UINT64_MAX;
        for (int sgn : {1, -1}) {
            const int nx = lx + sgn * dxp, ny = ly + sgn * dyp;
            if (nx < 0 || nx >= w || ny < 0 || ny >= h) continue;
            const int j = (ny * w + nx) * per_px + slot;
            if (j >= int(ctx.n) || words[j] == ctx.clear_word) continue;
            const uint64_t d = keys_[j] > p.key ? keys_[j] - p.key : p.key - keys_[j];
            if (d < bestd) bestd = d, best = j;
        }
        return best;
    };
    const int b = pick(1, 0), c = pick(0, 1);
    double sx = 0, sy = 0;
    const double xb = b >= 0 ? double(X_[b] - X_[a]) : 0, yb = b >= 0 ? double(Y_[b] - Y_[a]) : 0;
    const double xc = c >= 0 ? double(X_[c] - X_[a]) : 0, yc = c >= 0 ? double(Y_[c] - Y_[a]) : 0;
    const double zb = b >= 0 ? double(keys_[b]) - p.key : 0, zc = c >= 0 ? double(keys_[c]) - p.key : 0;
    const double det = xb * yc - yb * xc;
    if (b >= 0 && c >= 0 && det != 0) {
        sx = (zb * yc - yb * zc) / det;
        sy = (xb * zc - zb * xc) / det;
    } else {
        if (b >= 0 && xb != 0) sx = zb / xb;
        if (c >= 0 && yc != 0) sy = (zc - sx * xc) / yc;
    }
    p.dx = q32(sx * double(1 << kSlopeFrac));
    p.dy = q32(sy * double(1 << kSlopeFrac));
    return p;
}

CompressResult AnchorCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    CompressResult res;
    const uint32_t S = ctx.n;
    last_samples_ = S;
    if (S == 0 || max_mode(ctx) == 0) return res;
    const uint32_t kmax = key_max(ctx.format);
    coords(ctx);
    keys_.resize(S);
    int first = -1;
    for (uint32_t i = 0; i < S; ++i) {
        keys_[i] = depth_key(ctx.format, in.words[i]);
        if (in.words[i] == ctx.clear_word) continue;
        if (keys_[i] > kmax) return res;
        if (first < 0) first = int(i);
    }
    auto need = [](int64_t e) { return bit_length(uint64_t(e < 0 ? -e : e)) + 1; };  // |e| <= 2^(k-1) - 1
    Plane pl[2];
    std::vector<uint8_t> sel(S, 0);
    uint32_t k1 = 1, k2 = 1;
    pl[0] = first >= 0 ? plane_at(ctx, in.words, uint32_t(first)) : Plane{};
    int64_t worst = -1;
    uint32_t worst_i = 0;
    for (uint32_t i = 0; i < S; ++i) {
        if (in.words[i] == ctx.clear_word) continue;
        const int64_t e = int64_t(keys_[i]) - predict(pl[0], X_[i], Y_[i], X_[pl[0].anchor], Y_[pl[0].anchor]);
        k1 = std::max(k1, need(e));
        const int64_t ae = e < 0 ? -e : e;
        if (ae > worst) worst = ae, worst_i = i;
    }
    // Second plane anchored where the first predicts worst; each sample takes the closer plane.
    const bool try2 = worst > 0;
    if (try2) {
        pl[1] = plane_at(ctx, in.words, worst_i);
        for (uint32_t i = 0; i < S; ++i) {
            if (in.words[i] == ctx.clear_word) continue;
            const int64_t e0 = int64_t(keys_[i]) - predict(pl[0], X_[i], Y_[i], X_[pl[0].anchor], Y_[pl[0].anchor]);
            const int64_t e1 = int64_t(keys_[i]) - predict(pl[1], X_[i], Y_[i], X_[pl[1].anchor], Y_[pl[1].anchor]);
            sel[i] = (e1 < 0 ? -e1 : e1) < (e0 < 0 ? -e0 : e0);
            k2 = std::max(k2, need(sel[i] ? e1 : e0));
        }
    }
    uint32_t L = 0, planes = 1;
    for (uint32_t l = 1; l <= max_mode(ctx) && !L; ++l) {
        if (k1 <= 32 && residual_bits(S, l, 1) >= int(k1)) L = l, planes = 1;
        else if (try2 && k2 <= 32 && residual_bits(S, l, 2) >= int(k2)) L = l, planes = 2;
    }
    if (!L) return res;
    if (planes == 1) std::fill(sel.begin(), sel.end(), 0);
    const int k = residual_bits(S, L, planes);
    const uint32_t ib = bit_length(S > 1 ? S - 1 : 0);
    BitWriter bw(out, L * kLineBytes);
    bw.put(planes - 1, 1);
    for (uint32_t p = 0; p < planes; ++p) {
        bw.put(pl[p].anchor, ib);
        bw.put(pl[p].key, 32);
        bw.put(uint32_t(pl[p].dx), 32);
        bw.put(uint32_t(pl[p].dy), 32);
    }
    if (planes == 2)
        for (uint32_t i = 0; i < S; ++i) bw.put(sel[i], 1);
    const int64_t bias = (int64_t(1) << (k - 1)) - 1;
    for (uint32_t i = 0; i < S; ++i) {
        uint64_t v = (uint64_t(1) << k) - 1;  // cleared
        if (in.words[i] != ctx.clear_word) {
            const Plane& P = pl[sel[i]];
            v = uint64_t(int64_t(keys_[i]) - predict(P, X_[i], Y_[i], X_[P.anchor], Y_[P.anchor]) + bias);
        }
        bw.put(uint32_t(v), uint32_t(k));
    }
    res.ok = true;
    res.mode = uint8_t(L);
    res.lines = L;
    return res;
}

bool AnchorCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                             TileSamples& out) {
    out.refs_valid = false;
    const uint32_t S = ctx.n;
    last_samples_ = S;
    if (mode == 0 || mode > max_mode(ctx) || lines != mode) return false;
    const uint32_t kmax = key_max(ctx.format);
    BitReader br(in, lines * kLineBytes);
    const uint32_t planes = br.get(1) + 1;
    const int k = residual_bits(S, lines, planes);
    if (k < 1) return false;
    const uint32_t ib = bit_length(S > 1 ? S - 1 : 0);
    Plane pl[2];
    for (uint32_t p = 0; p < planes; ++p) {
        pl[p].anchor = br.get(ib);
        pl[p].key = br.get(32);
        pl[p].dx = int32_t(br.get(32));
        pl[p].dy = int32_t(br.get(32));
        if (pl[p].anchor >= S || pl[p].key > kmax) return false;
    }
    coords(ctx);
    for (uint32_t i = 0; i < S; ++i) out.words[i] = planes == 2 ? br.get(1) : 0;
    const uint64_t clear_code = (uint64_t(1) << k) - 1;
    const int64_t bias = (int64_t(1) << (k - 1)) - 1;
    for (uint32_t i = 0; i < S; ++i) {
        const uint64_t v = br.get(uint32_t(k));
        const uint32_t s = out.words[i];
        if (v == clear_code) {
            if (s != 0) return false;  // the encoder gives cleared samples selector 0
            out.words[i] = ctx.clear_word;
            continue;
        }
        const Plane& P = pl[s];
        const int64_t key = predict(P, X_[i], Y_[i], X_[P.anchor], Y_[P.anchor]) + int64_t(v) - bias;
        if (key < 0 || key > int64_t(kmax)) return false;
        out.words[i] = key_to_stored(ctx.format, uint32_t(key));
        if (out.words[i] == ctx.clear_word) return false;
    }
    if (br.overrun()) return false;
    if (!br.rest_is_zero()) return false;  // the encoder leaves the padding zero
    return true;
}

}  // namespace stochz
